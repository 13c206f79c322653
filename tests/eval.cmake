# slamdb_eval end to end: the built tool on the real ground truths
# (SLAMDB_SHARED_DATA_DIR) and on a database written through the db API.
slamdb_add_test(eval_tool_test
  LABELS integration real_data
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/eval_tool_test.cc
  LIBS slamdb_eval slamdb_db)
add_dependencies(eval_tool_test slamdb_eval_tool)
