# The palpa command: wiring only.
add_executable(palpa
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
  simulate_command.cpp
  train_command.cpp
  view_options.cpp
)
target_link_libraries(palpa PRIVATE palpa_core palpa_haptics palpa_organs palpa_data palpa_ui CLI11::CLI11
                                    nlohmann_json::nlohmann_json)
target_compile_definitions(palpa PRIVATE PALPA_VERSION="${PROJECT_VERSION}")
