# palpa_core: numerical heart. Eigen and threads only.
add_library(palpa_core
  src/triangle_mesh.cpp
  src/procedural_shapes.cpp
  src/geometry_kernels.cpp
  src/mesh_bvh.cpp
  src/self_intersection.cpp
  src/region_select.cpp
  src/lattice_builder.cpp
  src/calibration.cpp
  src/lattice_solver.cpp
  src/hex_volume.cpp
  src/surface_bond.cpp
  src/finger_coupling.cpp
  src/grasp.cpp
  src/hermite.cpp
  src/node_tangents.cpp
  src/parallel_for.cpp
  src/region_subdivision.cpp
  src/surface_model.cpp
  src/surface_follower.cpp
  src/servo_sample.cpp
)
target_include_directories(palpa_core PUBLIC include)
target_link_libraries(palpa_core PUBLIC Eigen3::Eigen Threads::Threads)
# The lattice kernels are the 1 kHz path: let the compiler unroll and vectorise them, and
# inline sqrt (nothing in core reads errno).
# -fno-trapping-math: the spring law's selects may evaluate both sides (no code here relies
# on floating-point traps), which lets its loop vectorise.
target_compile_options(palpa_core PRIVATE -O3 -fno-math-errno -fno-trapping-math)
