# palpa bench's sections: the measurements behind the report (core, haptics and the organs).
add_library(palpa_bench STATIC
  bench/accuracy.cpp
  bench/fem_accuracy.cpp
  bench/jaw_thresholds.cpp
  bench/paper_tables.cpp
  bench/servo_period.cpp
  bench/stability.cpp
)
target_include_directories(palpa_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(palpa_bench PUBLIC palpa_core palpa_haptics palpa_organs palpa_data
                                  nlohmann_json::nlohmann_json)

# The palpa command: wiring only.
add_executable(palpa
  bench_command.cpp
  main.cpp
  organ_options.cpp
  organs_command.cpp
  review_command.cpp
  score_command.cpp
  servo_check_command.cpp
  session_finish.cpp
  session_scene.cpp
  session_view.cpp
  sessions_command.cpp
  source_options.cpp
  simulate_command.cpp
  sync_command.cpp
  task_view.cpp
  train_command.cpp
  view_options.cpp
)
target_link_libraries(palpa PRIVATE palpa_core palpa_haptics palpa_organs palpa_data palpa_centre palpa_ui palpa_bench CLI11::CLI11
                                    nlohmann_json::nlohmann_json)
target_compile_definitions(palpa PRIVATE PALPA_VERSION="${PROJECT_VERSION}")
