# The database layer: the only code that includes sqlite3.h.

# schema/slamdb.sql is the single source of truth; it is compiled in as
# SchemaSql() and regenerated whenever the .sql file changes.
set(SLAMDB_SCHEMA_SQL ${PROJECT_SOURCE_DIR}/schema/slamdb.sql)
set(SLAMDB_SCHEMA_CC ${CMAKE_CURRENT_BINARY_DIR}/schema_sql.cc)
add_custom_command(
  OUTPUT ${SLAMDB_SCHEMA_CC}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${SLAMDB_SCHEMA_SQL} -DOUTPUT=${SLAMDB_SCHEMA_CC}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_schema.cmake
  DEPENDS ${SLAMDB_SCHEMA_SQL} ${CMAKE_CURRENT_SOURCE_DIR}/embed_schema.cmake
  COMMENT "Embedding schema/slamdb.sql"
  VERBATIM)

# schema/colmap.sql (COLMAP 3.8's database.db schema, for the export) is
# compiled in the same way as ColmapSchemaSql().
set(SLAMDB_COLMAP_SQL ${PROJECT_SOURCE_DIR}/schema/colmap.sql)
set(SLAMDB_COLMAP_SQL_CC ${CMAKE_CURRENT_BINARY_DIR}/colmap_schema_sql.cc)
add_custom_command(
  OUTPUT ${SLAMDB_COLMAP_SQL_CC}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${SLAMDB_COLMAP_SQL} -DOUTPUT=${SLAMDB_COLMAP_SQL_CC}
          -DFUNCTION=ColmapSchemaSql -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_schema.cmake
  DEPENDS ${SLAMDB_COLMAP_SQL} ${CMAKE_CURRENT_SOURCE_DIR}/embed_schema.cmake
  COMMENT "Embedding schema/colmap.sql"
  VERBATIM)

add_library(slamdb_db
  blob.cc
  colmap_database.cc
  database.cc
  database_writer.cc
  map_delta_batch.cc
  point_move_filter.cc
  sqlite_util.cc
  ${SLAMDB_SCHEMA_CC}
  ${SLAMDB_COLMAP_SQL_CC}
)
target_include_directories(slamdb_db PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_db PUBLIC slamdb_scene SQLite::SQLite3 Threads::Threads)

slamdb_add_test(db_test
  SOURCES blob_test.cc colmap_database_test.cc database_test.cc database_writer_test.cc
          map_delta_batch_test.cc point_move_filter_test.cc
  LIBS slamdb_db)
