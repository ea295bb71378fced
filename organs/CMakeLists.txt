# palpa_organs: mesh loading through VTK readers. VTK stays private to this folder.
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel FiltersCore FiltersGeneral
             IOGeometry IOLegacy IOPLY IOXML)
add_library(palpa_organs
  src/mesh_loader.cpp
  src/mesh_writer.cpp
)
target_include_directories(palpa_organs PUBLIC include)
target_link_libraries(palpa_organs PUBLIC palpa_core PRIVATE ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS palpa_organs MODULES ${VTK_LIBRARIES})
