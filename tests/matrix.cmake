# slamdb_matrix end to end on the shipped sample (and one kitti00_200 cell
# when ../shared/data is there).
slamdb_add_test(matrix_test
  LABELS integration real_data
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/matrix_test.cc
  LIBS slamdb_db slamdb_util)
add_dependencies(matrix_test slamdb_matrix_tool slamdb_run_tool slamdb_perturb_tool
  slamdb_eval_tool)
