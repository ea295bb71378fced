# palpa_ui: the VTK views (trainer window, stereo, review, offscreen images). VTK stays private
# to this folder; the public headers name core types only.
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel CommonTransforms FiltersCore
             FiltersSources FiltersGeneral RenderingCore RenderingOpenGL2 RenderingFreeType
             RenderingAnnotation InteractionStyle InteractionWidgets ChartsCore
             RenderingContext2D RenderingContextOpenGL2 ViewsContext2D IOImage IOOggTheora)
add_library(palpa_ui
  src/bruise.cpp
  src/force_bar.cpp
  src/lattice_scene.cpp
  src/organ_view.cpp
  src/plot_image.cpp
  src/review_window.cpp
  src/stereo_mode.cpp
  src/task_overlay.cpp
  src/tool_cues.cpp
  src/trainer_window.cpp
  src/view_video.cpp
  src/window_png.cpp
  src/x_display.cpp
  # review: timeline, chart, video
  src/review_timeline.cpp
  src/force_chart.cpp
  src/video_writer.cpp
  # end review
)
target_include_directories(palpa_ui PUBLIC include PRIVATE src)
# X11 and GLX: to say clearly when there is no display (VTK would abort), and to ask it for a
# quad-buffer stereo visual.
find_package(X11 REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS GLX)
target_link_libraries(palpa_ui PUBLIC palpa_core PRIVATE ${VTK_LIBRARIES} X11::X11 OpenGL::GLX)
vtk_module_autoinit(TARGETS palpa_ui MODULES ${VTK_LIBRARIES})
