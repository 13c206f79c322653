cmake_minimum_required(VERSION 3.16)
project(slamdb VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra)
# Clang checks the lock annotations (util/thread_annotations.h): a guarded
# member touched without its mutex does not compile. The clang builds are
# tools/fuzz.sh's and tools/sanitize.sh's ThreadSanitizer build.
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_compile_options(-Wthread-safety -Werror=thread-safety)
endif()

# ccache when it is installed (tools/install_deps.sh installs it). base_dir
# makes the absolute paths of a clone in another folder relative, so a fresh
# clone (CI's) compiles from the cache the developer's build left; no hash of
# the build folder either, so -g builds (the fuzz build) hit as well.
# (ccache 4.7 takes its settings from the environment only, hence env.)
find_program(SLAMDB_CCACHE ccache)
find_program(SLAMDB_ENV env)
if(SLAMDB_CCACHE AND SLAMDB_ENV AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${SLAMDB_ENV} CCACHE_BASEDIR=${CMAKE_SOURCE_DIR}
      CCACHE_NOHASHDIR=1 ${SLAMDB_CCACHE})
endif()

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
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d videoio)
find_package(Ceres REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Threads REQUIRED)
# The YAML parser under src/util/yaml.cc (camera files, config); Debian ships 0.7.0.
find_package(yaml-cpp 0.7 REQUIRED CONFIG)
# Header-only command-line parser of the tools (src/app/cli.cc); Debian ships 2.1.2.
find_package(CLI11 2.1 REQUIRED CONFIG)

# Where the tests find the shipped schema, the default config and ../shared/data.
set(SLAMDB_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set(SLAMDB_SHARED_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../shared/data CACHE PATH
    "Real sequences used by integration tests (skipped when absent)")

if(SLAMDB_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

if(SLAMDB_BUILD_TESTS)
  # The paths the tests use (tests/test_paths.h), in one generated file.
  set(SLAMDB_TESTS_TOOLS_DIR ${CMAKE_BINARY_DIR}/tools)
  configure_file(tests/test_paths.cc.in ${CMAKE_BINARY_DIR}/test_paths.cc @ONLY)
  add_library(slamdb_test_paths STATIC ${CMAKE_BINARY_DIR}/test_paths.cc)
  target_include_directories(slamdb_test_paths PUBLIC ${PROJECT_SOURCE_DIR}/tests)
endif()

# slamdb_add_test(name [ONE_PROCESS] [LABELS l...] SOURCES... LIBS...): a
# GoogleTest binary registered with ctest, one ctest test per GoogleTest test;
# ONE_PROCESS registers the binary as one test instead (for suites that share
# one expensive SetUpTestSuite). LABELS (default unit) are the tiers ctest -L
# selects: unit (no tool run but --help, no real data), integration (runs the tools),
# real_data (reads ../shared/data), external (runs colmap or chromium).
function(slamdb_add_test name)
  if(NOT SLAMDB_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(T "ONE_PROCESS" "" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT T_LABELS)
    set(T_LABELS unit)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} slamdb_test_paths
                        GTest::gtest GTest::gtest_main GTest::gmock)
  set(env "SLAMDB_TOOLS_DIR=${CMAKE_BINARY_DIR}/tools")
  # One label string per binary, e.g. integration+real_data: the properties
  # of discovered tests are written out unquoted, which splits a list, and
  # ctest -L takes a regular expression, so -L real_data still selects it.
  string(REPLACE ";" "+" label "${T_LABELS}")
  if(T_ONE_PROCESS)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES ENVIRONMENT "${env}" LABELS "${label}")
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
        PROPERTIES ENVIRONMENT "${env}" LABELS "${label}")
  endif()
endfunction()

include(GNUInstallDirs)
add_subdirectory(src)
add_subdirectory(tools)
# cmake --install BUILD --prefix P: the tools in P/bin; the schema, default
# config, docs and the demo sample in P/share/slamdb. The tools need none of
# these at run time (schema and vocabulary are compiled in); they are there
# for the user (SQL, the config to edit, the docs).
install(DIRECTORY schema config docs DESTINATION ${CMAKE_INSTALL_DATADIR}/slamdb)
install(DIRECTORY data/synth_room DESTINATION ${CMAKE_INSTALL_DATADIR}/slamdb/data)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DATADIR}/slamdb)
if(SLAMDB_BUILD_TESTS)
  add_subdirectory(tests)
endif()
# libFuzzer targets (clang; configure with
# -DSLAMDB_SANITIZE=address,undefined,fuzzer-no-link): tools/fuzz.sh.
option(SLAMDB_FUZZ "Build the libFuzzer targets in tests/fuzz" OFF)
if(SLAMDB_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
