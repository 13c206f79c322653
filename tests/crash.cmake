# Crash safety: slamdb_run killed with SIGKILL at random moments.
slamdb_add_test(crash_test
  LABELS integration real_data
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/crash_test.cc
  LIBS slamdb_db slamdb_util)
add_dependencies(crash_test slamdb_run_tool)
target_compile_definitions(crash_test PRIVATE SLAMDB_SQLITE3_CLI="${SLAMDB_SQLITE3_CLI}")
add_dependencies(crash_test slamdb_report_tool)
