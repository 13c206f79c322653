cmake_minimum_required(VERSION 3.16)
project(slamdb VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra)

option(SLAMDB_BUILD_TESTS "Build the unit and integration tests" ON)
# -DSLAMDB_SANITIZE=address,undefined (or thread) builds everything with those
# sanitizers (tools/fuzz.sh uses it; any such build goes in its own folder).
set(SLAMDB_SANITIZE "" CACHE STRING "Sanitizers to build with (-fsanitize=...)")
if(SLAMDB_SANITIZE)
  add_compile_options(-fsanitize=${SLAMDB_SANITIZE} -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${SLAMDB_SANITIZE})
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d)
find_package(Ceres REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Threads REQUIRED)

# Where the tests find the shipped schema, the default config and ../shared/data.
set(SLAMDB_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set(SLAMDB_SHARED_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../shared/data CACHE PATH
    "Real sequences used by integration tests (skipped when absent)")

if(SLAMDB_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# slamdb_add_test(name [ONE_PROCESS] SOURCES... LIBS...): a GoogleTest binary
# registered with ctest, one ctest test per GoogleTest test; ONE_PROCESS
# registers the binary as one test instead (for suites that share one
# expensive SetUpTestSuite).
function(slamdb_add_test name)
  if(NOT SLAMDB_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(T "ONE_PROCESS" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
      SLAMDB_SOURCE_DIR="${SLAMDB_SOURCE_DIR}"
      SLAMDB_SHARED_DATA_DIR="${SLAMDB_SHARED_DATA_DIR}"
      SLAMDB_TOOLS_DIR="${CMAKE_BINARY_DIR}/tools")
  if(T_ONE_PROCESS)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES
        ENVIRONMENT "SLAMDB_TOOLS_DIR=${CMAKE_BINARY_DIR}/tools")
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
        PROPERTIES ENVIRONMENT "SLAMDB_TOOLS_DIR=${CMAKE_BINARY_DIR}/tools")
  endif()
endfunction()

add_subdirectory(src)
add_subdirectory(tools)
if(SLAMDB_BUILD_TESTS)
  add_subdirectory(tests)
endif()
# libFuzzer targets (clang; configure with
# -DSLAMDB_SANITIZE=address,undefined,fuzzer-no-link): tools/fuzz.sh.
option(SLAMDB_FUZZ "Build the libFuzzer targets in tests/fuzz" OFF)
if(SLAMDB_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
