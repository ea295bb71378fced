include(GoogleTest)

# Shared test helpers: the operator-new counter and paths to ../shared.
add_library(palpa_test_support OBJECT support/alloc_counter.cpp)
target_include_directories(palpa_test_support PUBLIC support)
# Count the C allocation functions too, in everything linked statically into a test.
target_link_options(palpa_test_support INTERFACE
  "LINKER:--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=posix_memalign,--wrap=aligned_alloc")
target_compile_definitions(palpa_test_support PUBLIC
  PALPA_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
  PALPA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

function(palpa_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE palpa_test_support GTest::gtest_main ${PALPA_TEST_LIBS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

set(PALPA_TEST_LIBS palpa_core)
palpa_test(palpa_core_tests
  core/geometry_kernels_test.cpp
  core/triangle_mesh_test.cpp
  core/mesh_bvh_test.cpp
  core/grasp_slide_test.cpp
  core/self_intersection_test.cpp
  core/region_select_test.cpp
  core/lattice_test.cpp
  core/calibration_test.cpp
  core/lattice_solver_test.cpp
  core/node_tangents_test.cpp
  core/grasp_test.cpp
  core/jaw_grip_test.cpp
  core/solver_stability_test.cpp
  core/hermite_test.cpp
  core/triple_buffer_test.cpp
  core/spsc_ring_test.cpp
  core/region_subdivision_test.cpp
  core/surface_model_test.cpp
  core/surface_follower_test.cpp
  core/graded_lattice_test.cpp
  core/spring_kernel_test.cpp
)

set(PALPA_TEST_LIBS palpa_haptics)
palpa_test(palpa_haptics_tests haptics/trajectory_test.cpp haptics/force_safety_test.cpp
  haptics/keyframe_script_test.cpp haptics/scripted_device_test.cpp
  haptics/tool_machine_test.cpp haptics/servo_loop_test.cpp haptics/mouse_device_test.cpp
  haptics/replay_capture_test.cpp haptics/damage_log_test.cpp haptics/probe_slide_test.cpp
  haptics/jaw_tool_test.cpp)

set(PALPA_TEST_LIBS palpa_data palpa_haptics)
palpa_test(palpa_data_tests data/session_store_test.cpp data/recorder_test.cpp
  data/scenario_test.cpp data/metrics_test.cpp data/scoring_test.cpp data/key_frames_test.cpp)
target_link_libraries(palpa_data_tests PRIVATE SQLite::SQLite3)
target_sources(palpa_data_tests PRIVATE data/sample_spill_test.cpp)

# The centre database against a real PostgreSQL server, started per suite in a temporary
# folder (tests/support/postgres_server.h). The samples test reads data's kSampleFields.
set(PALPA_TEST_LIBS palpa_centre)
palpa_test(palpa_centre_tests centre/centre_schema_test.cpp centre/station_sync_test.cpp
  centre/sample_block_test.cpp centre/read_ahead_test.cpp
  centre/scoring_queue_test.cpp
  support/postgres_server.cpp)
target_include_directories(palpa_centre_tests PRIVATE ${PROJECT_SOURCE_DIR}/data/include)
target_link_libraries(palpa_centre_tests PRIVATE PkgConfig::PQXX PkgConfig::PQ SQLite::SQLite3
                                                 nlohmann_json::nlohmann_json)

set(PALPA_TEST_LIBS palpa_organs)
palpa_test(palpa_organs_tests organs/mesh_loader_test.cpp organs/surface_on_shared_meshes_test.cpp
  organs/procedural_organs_test.cpp organs/mesh_repair_test.cpp organs/two_hands_test.cpp)
# The format tests write their fixtures through VTK's writers and assimp's exporter.
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel IOGeometry IOLegacy IOPLY IOXML)
find_package(assimp 5 REQUIRED)
target_sources(palpa_organs_tests PRIVATE organs/mesh_formats_test.cpp organs/organ_catalog_test.cpp
  organs/shared_mesh_repair_test.cpp)
target_sources(palpa_organs_tests PRIVATE organs/fuzz_regressions_test.cpp)
target_link_libraries(palpa_organs_tests PRIVATE ${VTK_LIBRARIES} assimp::assimp palpa_haptics)
vtk_module_autoinit(TARGETS palpa_organs_tests MODULES ${VTK_LIBRARIES})

# The views need an X display: the tests start a private Xvfb when DISPLAY does not answer.
find_package(X11 REQUIRED)
add_library(palpa_xvfb OBJECT support/xvfb_environment.cpp)
target_link_libraries(palpa_xvfb PUBLIC X11::X11 GTest::gtest)
set(PALPA_TEST_LIBS palpa_ui palpa_xvfb)
palpa_test(palpa_ui_tests ui/stereo_mode_test.cpp ui/organ_view_test.cpp ui/trainer_style_test.cpp
  ui/review_timeline_test.cpp ui/force_chart_test.cpp ui/video_writer_test.cpp
  ui/trainer_cues_test.cpp)
target_include_directories(palpa_ui_tests PRIVATE ${PROJECT_SOURCE_DIR}/ui/src)
# The view, chart and video tests render their own windows and read the pixels back through
# VTK. One vtk_module_autoinit per target: a second would redefine its AUTOINIT_INCLUDE.
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel FiltersSources RenderingCore
             RenderingOpenGL2 InteractionStyle IOImage)
target_link_libraries(palpa_ui_tests PRIVATE ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS palpa_ui_tests MODULES ${VTK_LIBRARIES})

set(PALPA_TEST_LIBS palpa_organs)
palpa_test(palpa_app_tests app/simulate_command_test.cpp app/organs_command_test.cpp
  app/servo_check_command_test.cpp app/score_command_test.cpp app/sync_command_test.cpp
  app/centre_load_test.cpp support/postgres_server.cpp)
target_compile_definitions(palpa_app_tests PRIVATE PALPA_BINARY="$<TARGET_FILE:palpa>")
target_link_libraries(palpa_app_tests PRIVATE nlohmann_json::nlohmann_json Eigen3::Eigen
                                              SQLite::SQLite3 palpa_centre PkgConfig::PQXX)
add_dependencies(palpa_app_tests palpa)

# palpa bench's sections at their quick sizes.
set(PALPA_TEST_LIBS palpa_bench)
palpa_test(palpa_bench_tests app/bench_paper_tables_test.cpp app/bench_accuracy_test.cpp
  app/bench_stability_test.cpp app/bench_fem_accuracy_test.cpp app/bench_jaw_thresholds_test.cpp)

# train, review and score --images through the binary, on the tests' own X display.
set(PALPA_TEST_LIBS palpa_xvfb)
palpa_test(palpa_app_view_tests app/view_commands_test.cpp support/postgres_server.cpp)
target_compile_definitions(palpa_app_view_tests PRIVATE PALPA_BINARY="$<TARGET_FILE:palpa>")
target_link_libraries(palpa_app_view_tests PRIVATE nlohmann_json::nlohmann_json ${VTK_LIBRARIES}
                                                   PkgConfig::PQXX)
vtk_module_autoinit(TARGETS palpa_app_view_tests MODULES ${VTK_LIBRARIES})
add_dependencies(palpa_app_view_tests palpa)

add_executable(palpa_core_bench bench/core_bench.cpp)
target_link_libraries(palpa_core_bench PRIVATE palpa_core benchmark::benchmark)

add_executable(palpa_surface_bench bench/surface_bench.cpp)
target_link_libraries(palpa_surface_bench PRIVATE palpa_core benchmark::benchmark)

add_executable(palpa_organs_bench bench/organs_bench.cpp)
target_link_libraries(palpa_organs_bench PRIVATE palpa_organs benchmark::benchmark)
target_compile_definitions(palpa_organs_bench PRIVATE PALPA_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")

# The OpenHaptics backend compiled against the in-memory stand-in of the HD API
# (haptics/hd_standin), since the SDK is not on every machine. Where the SDK is found,
# palpa_haptics holds the backend and links libHD, whose symbols the stand-in would duplicate,
# so the stand-in tests are left out there.
if(NOT (HD_INCLUDE_DIR AND HD_LIBRARY))
  add_library(palpa_hd_standin STATIC haptics/hd_standin/hd_standin.cpp)
  target_include_directories(palpa_hd_standin PUBLIC haptics/hd_standin)
  add_library(palpa_openhaptics_standin STATIC
    ${PROJECT_SOURCE_DIR}/haptics/src/openhaptics_device.cpp)
  target_link_libraries(palpa_openhaptics_standin PUBLIC palpa_haptics palpa_hd_standin)
  set(PALPA_TEST_LIBS_SAVED ${PALPA_TEST_LIBS})
  set(PALPA_TEST_LIBS palpa_openhaptics_standin)
  palpa_test(palpa_openhaptics_tests haptics/openhaptics_device_test.cpp)
  set(PALPA_TEST_LIBS ${PALPA_TEST_LIBS_SAVED})
endif()

add_executable(palpa_haptics_bench bench/haptics_bench.cpp)
target_link_libraries(palpa_haptics_bench PRIVATE palpa_haptics benchmark::benchmark)

# palpa sync's upload rate into a local PostgreSQL server the bench starts itself (samples/s;
# the issue asks >= 500,000).
add_executable(palpa_centre_bench bench/centre_bench.cpp support/postgres_server.cpp)
target_include_directories(palpa_centre_bench PRIVATE support)
target_link_libraries(palpa_centre_bench PRIVATE palpa_centre PkgConfig::PQ benchmark::benchmark)

# The recorder's write rate into a database file (samples/s; needs >= 50,000).
add_executable(palpa_recorder_bench bench/recorder_bench.cpp)
target_link_libraries(palpa_recorder_bench PRIVATE palpa_data benchmark::benchmark)

# The FEM reference pipeline end to end (gmsh mesh -> CalculiX deck -> ccx -> reactions)
# against Sneddon's flat punch; gmsh's Python module is only on the system interpreter.
add_test(NAME FemReference.FlatPunchMatchesAnalytic
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/fem/punch_check.py)
set_tests_properties(FemReference.FlatPunchMatchesAnalytic PROPERTIES TIMEOUT 90)
