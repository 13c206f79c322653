add_library(slamdb_features
  orb_extractor.cc
)
target_include_directories(slamdb_features PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_features PUBLIC slamdb_geometry opencv_core opencv_features2d)
