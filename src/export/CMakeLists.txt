# Export of a run to other tools' formats: COLMAP's database.db (through the
# db layer) and sparse model files; the comparison of a run with COLMAP's
# models (colmap_check).
add_library(slamdb_export
  colmap_check.cc
  colmap_export.cc
  colmap_model.cc
)
target_include_directories(slamdb_export PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_export PUBLIC slamdb_db slamdb_geometry slamdb_util)

slamdb_add_test(export_test
  SOURCES colmap_check_test.cc colmap_export_test.cc colmap_model_test.cc
  LIBS slamdb_export)
