# slamdb_calibrate end to end: the shipped sample run with a wrong camera,
# refined back to the camera it was rendered with, plus the tool's errors.
slamdb_add_test(calibrate_tool_test
  LABELS integration real_data
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/calibrate_tool_test.cc
  LIBS slamdb_io slamdb_db)
add_dependencies(calibrate_tool_test slamdb_run_tool slamdb_calibrate_tool)
