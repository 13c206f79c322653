# Local mapping, the map owner: the atlas of maps, point triangulation,
# fusion, culling and local bundle adjustment for each new keyframe.
add_library(slamdb_mapping
  atlas.cc
  culling.cc
  fusion.cc
  global_ba.cc
  local_ba.cc
  local_mapper.cc
  loop_correction.cc
  map_merge.cc
  loop_detection.cc
  map_editor.cc
  mapping_context.cc
  place_recognition_worker.cc
  point_creation.cc
  sim3_check.cc
  triangulation_search.cc
)
target_include_directories(slamdb_mapping PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_mapping
  PUBLIC slamdb_estimators slamdb_place slamdb_scene slamdb_features
  PRIVATE slamdb_util)

slamdb_add_test(mapping_test
  SOURCES atlas_test.cc culling_test.cc fusion_test.cc local_ba_test.cc
          local_mapper_test.cc loop_detection_test.cc point_creation_test.cc
          triangulation_search_test.cc
  LIBS slamdb_mapping)

# Its own executable: tools/sanitize.sh runs it under ThreadSanitizer.
slamdb_add_test(global_ba_test
  SOURCES global_ba_test.cc
  LIBS slamdb_mapping)

# Local mapping on real ORB features with ground-truth poses (skipped
# without ../shared/data).
slamdb_add_test(mapping_real_test
  LABELS unit real_data
  SOURCES real_sequence_test.cc
  LIBS slamdb_mapping opencv_imgcodecs opencv_imgproc)
