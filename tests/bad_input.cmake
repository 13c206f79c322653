# The bad-input corpus (tests/bad_inputs) through the real tools.
slamdb_add_test(bad_input_test
  LABELS integration
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/bad_input_test.cc
  LIBS slamdb_db slamdb_util ${OpenCV_LIBS})
add_dependencies(bad_input_test slamdb_run_tool slamdb_eval_tool slamdb_report_tool
  slamdb_export_colmap_tool slamdb_recover_tool)
