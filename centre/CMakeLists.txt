# palpa_centre: the centre server's PostgreSQL database (schema, migrations, roles). libpqxx
# and libpq stay private to this folder; the public header names no pqxx type.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PQXX REQUIRED IMPORTED_TARGET GLOBAL libpqxx)
pkg_check_modules(PQ REQUIRED IMPORTED_TARGET GLOBAL libpq)
add_library(palpa_centre
  src/centre_db.cpp
  src/centre_schema.cpp
  src/pg_connection.cpp
  src/centre_source.cpp
  src/read_ahead.cpp
  src/sample_block.cpp
  src/session_upload.cpp
  src/scoring_queue.cpp
  src/station_sync.cpp
)
target_include_directories(palpa_centre PUBLIC include)
# The samples table is generated from data's kSampleFields, so the two databases cannot drift;
# sync reads the station's sessions through data's SessionStore (its SQLite stays private).
target_link_libraries(palpa_centre PUBLIC palpa_data palpa_core PRIVATE PkgConfig::PQXX PkgConfig::PQ)
