cmake_minimum_required(VERSION 3.25)
# C is enabled because VTK's CMake config needs it (organs/ and ui/).
project(palpa VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(PALPA_WERROR "Treat warnings as errors" ON)
option(PALPA_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(PALPA_TSAN "Build with ThreadSanitizer" OFF)
option(PALPA_BUILD_TESTS "Build tests and benchmarks" ON)
option(PALPA_FUZZ "Build the libFuzzer targets in tests/fuzz (needs clang)" OFF)
# A station's build runs on the machine it was built on: -march=native lets the spring law's
# passes use the widest vectors the CPU has. Every target takes the same flag, as Eigen's
# objects must agree on alignment. OFF for a binary that must run on any x86-64.
option(PALPA_NATIVE "Tune for the building machine's CPU (-march=native)" ON)

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
if(PALPA_NATIVE)
  # Without AVX-512: GCC 12's AVX-512 intrinsics trip -Wmaybe-uninitialized inside Eigen's
  # reductions (a false positive), and 256-bit vectors already hold four springs.
  add_compile_options(-march=native -mno-avx512f)
endif()
if(PALPA_WERROR)
  add_compile_options(-Werror)
endif()
if(PALPA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(PALPA_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(SQLite3 REQUIRED)

add_subdirectory(core)
add_subdirectory(haptics)
add_subdirectory(organs)
add_subdirectory(data)
add_subdirectory(centre)
add_subdirectory(ui)
add_subdirectory(app)

if(PALPA_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
  add_subdirectory(tests)
endif()
if(PALPA_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
