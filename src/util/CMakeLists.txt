add_library(slamdb_util
  json.cc
  log.cc
  output_path.cc
  process_stats.cc
  string_util.cc
  subprocess.cc
  yaml.cc
)
target_include_directories(slamdb_util PUBLIC ${PROJECT_SOURCE_DIR}/src)
# yaml-cpp reads YAML (yaml.cc only); the YamlNode API hides it.
target_link_libraries(slamdb_util PUBLIC Threads::Threads PRIVATE yaml-cpp)

slamdb_add_test(util_test
  SOURCES util_test.cc process_stats_test.cc
  LIBS slamdb_util)

slamdb_add_test(yaml_test
  SOURCES yaml_test.cc
  LIBS slamdb_util)
