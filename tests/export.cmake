# slamdb_export_colmap end to end: a run of the shipped sample exported and
# read back, checked and reconstructed by the real COLMAP (the colmap binary
# found here; those parts skip when it is absent), plus the tool's errors.
find_program(SLAMDB_COLMAP_EXECUTABLE colmap)
if(SLAMDB_COLMAP_EXECUTABLE)
  set(SLAMDB_COLMAP_FOR_TESTS ${SLAMDB_COLMAP_EXECUTABLE})
else()
  set(SLAMDB_COLMAP_FOR_TESTS "")
endif()
slamdb_add_test(export_colmap_test
  LABELS integration external
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/export_colmap_test.cc
  LIBS slamdb_export)
target_compile_definitions(export_colmap_test PRIVATE
    SLAMDB_COLMAP="${SLAMDB_COLMAP_FOR_TESTS}"
    SLAMDB_SQLITE3_CLI="${SLAMDB_SQLITE3_CLI}")
add_dependencies(export_colmap_test slamdb_run_tool slamdb_export_colmap_tool)
