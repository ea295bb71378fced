# palpa_centre: the centre server's PostgreSQL database (schema, migrations, roles). libpqxx
# and libpq stay private to this folder; the public header names no pqxx type.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PQXX REQUIRED IMPORTED_TARGET GLOBAL libpqxx)
pkg_check_modules(PQ REQUIRED IMPORTED_TARGET GLOBAL libpq)
add_library(palpa_centre
  src/centre_db.cpp
  src/centre_schema.cpp
)
target_include_directories(palpa_centre PUBLIC include)
# The samples table is generated from data's kSampleFields, a header-only list, so the two
# databases cannot drift; only that header is used, not palpa_data (nor SQLite).
target_include_directories(palpa_centre PRIVATE ${PROJECT_SOURCE_DIR}/data/include)
target_link_libraries(palpa_centre PUBLIC palpa_core PRIVATE PkgConfig::PQXX PkgConfig::PQ)
