add_library(slamdb_scene
  map.cc
  types.cc
)
target_include_directories(slamdb_scene PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_scene PUBLIC slamdb_features)

slamdb_add_test(scene_test
  SOURCES map_test.cc types_test.cc
  LIBS slamdb_scene)
