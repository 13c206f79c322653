# slamdb_bench end to end on the shipped sample and a perturbed copy of it.
slamdb_add_test(bench_test
  LABELS integration
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/bench_test.cc
  LIBS slamdb_db slamdb_util)
add_dependencies(bench_test slamdb_bench_tool)
