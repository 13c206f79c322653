# Input layer on the real sequences (skipped when SLAMDB_SHARED_DATA_DIR is
# absent) and on EuRoC / KITTI / plain-folder layouts built from them.
slamdb_add_test(io_datasets_test
  LABELS integration real_data
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/io_datasets_test.cc
  LIBS slamdb_io)
