# Integration tests of the database layer: a realistic database queried with
# the real sqlite3 command-line shell (the README's examples and the views).
find_program(SLAMDB_SQLITE3_CLI sqlite3)
slamdb_add_test(db_sqlite_cli_test
  LABELS integration
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/db_sqlite_cli_test.cc
  LIBS slamdb_db)
target_compile_definitions(db_sqlite_cli_test PRIVATE
    SLAMDB_SQLITE3_CLI="${SLAMDB_SQLITE3_CLI}")

# slamdb_db_bench on a real sequence (skipped without ../shared/data).
slamdb_add_test(db_bench_tool_test
  LABELS integration real_data
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/db_bench_tool_test.cc
  LIBS slamdb_util)
add_dependencies(db_bench_tool_test slamdb_db_bench_tool)

# The SQL guide (schema/examples.sql) on a real run through the sqlite3 shell.
# One process: its four tests share the SetUpTestSuite run of the sample.
slamdb_add_test(sql_examples_test ONE_PROCESS
  LABELS integration
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/sql_examples_test.cc
  LIBS slamdb_db)
target_compile_definitions(sql_examples_test PRIVATE
    SLAMDB_SQLITE3_CLI="${SLAMDB_SQLITE3_CLI}")
add_dependencies(sql_examples_test slamdb_run_tool slamdb_perturb_tool)
