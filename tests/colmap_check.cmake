# slamdb_colmap_check end to end: the real COLMAP mapper on slamdb's matches
# of a prefix of a real sequence, read back and compared, then a corrupted
# pose flagged (skipped without the colmap binary found here or without
# ../shared/data); the comparison, --full-pipeline's command lines and the
# tool's user errors with a stand-in colmap script (always run).
find_program(SLAMDB_COLMAP_EXECUTABLE colmap)
if(SLAMDB_COLMAP_EXECUTABLE)
  set(SLAMDB_COLMAP_CHECK_COLMAP ${SLAMDB_COLMAP_EXECUTABLE})
else()
  set(SLAMDB_COLMAP_CHECK_COLMAP "")
endif()
slamdb_add_test(colmap_check_test
  LABELS integration real_data external
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/colmap_check_test.cc
  LIBS slamdb_export)
target_compile_definitions(colmap_check_test PRIVATE
    SLAMDB_COLMAP="${SLAMDB_COLMAP_CHECK_COLMAP}")
add_dependencies(colmap_check_test slamdb_run_tool slamdb_colmap_check_tool)
