# palpa_ui: the VTK views (trainer window, stereo, review, offscreen images). VTK stays private
# to this folder; the public headers name core types only.
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel CommonTransforms FiltersCore
             FiltersSources FiltersGeneral RenderingCore RenderingOpenGL2 RenderingFreeType
             RenderingAnnotation InteractionStyle InteractionWidgets ChartsCore
             RenderingContext2D RenderingContextOpenGL2 ViewsContext2D IOImage IOOggTheora)
add_library(palpa_ui
  src/lattice_scene.cpp
  src/organ_view.cpp
  src/review_window.cpp
  src/stereo_mode.cpp
  src/trainer_window.cpp
  src/view_video.cpp
  # review: timeline, chart, video
  src/review_timeline.cpp
  src/force_chart.cpp
  src/video_writer.cpp
  # end review
)
target_include_directories(palpa_ui PUBLIC include PRIVATE src)
find_package(X11 REQUIRED)  # to say clearly when there is no display, before VTK aborts
target_link_libraries(palpa_ui PUBLIC palpa_core PRIVATE ${VTK_LIBRARIES} X11::X11)
vtk_module_autoinit(TARGETS palpa_ui MODULES ${VTK_LIBRARIES})
