# palpa_data: the SQLite session store, the recorder thread, scenarios, metrics and scoring.
# SQLite stays private to this folder.
add_library(palpa_data
  src/key_frames.cpp
  src/metrics.cpp
  src/process_identity.cpp
  src/recorder.cpp
  src/sample_spill.cpp
  src/scenario.cpp
  src/schema.cpp
  src/scoring.cpp
  src/session_store.cpp
  src/sqlite_db.cpp
  src/sqlite_statement.cpp
)
target_include_directories(palpa_data PUBLIC include)
# The built-in scenarios are read from the source tree unless PALPA_DATA_DIR says otherwise.
target_compile_definitions(palpa_data PRIVATE PALPA_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_link_libraries(palpa_data PUBLIC palpa_core nlohmann_json::nlohmann_json
                                 PRIVATE SQLite::SQLite3)
