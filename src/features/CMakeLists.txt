add_library(slamdb_features
  keypoint_grid.cc
  matcher.cc
  orb_extractor.cc
  orb_pattern.cc
)
target_include_directories(slamdb_features PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_features
  PUBLIC slamdb_geometry opencv_core
  PRIVATE slamdb_util opencv_imgproc opencv_features2d)

slamdb_add_test(features_test
  LABELS unit real_data
  SOURCES keypoint_grid_test.cc matcher_test.cc orb_extractor_test.cc
  LIBS slamdb_features slamdb_util opencv_imgproc opencv_imgcodecs
       opencv_features2d)

# Extraction timing on a real sequence; see orb_extractor_bench.cc.
add_executable(orb_extractor_bench orb_extractor_bench.cc)
target_link_libraries(orb_extractor_bench PRIVATE slamdb_features slamdb_io)

# The same extraction on frames the bench saved, without OpenCV's image
# codecs, so that it runs under Valgrind (see orb_bench_frames.h).
add_executable(orb_extractor_replay orb_extractor_replay.cc)
target_link_libraries(orb_extractor_replay PRIVATE slamdb_features)
