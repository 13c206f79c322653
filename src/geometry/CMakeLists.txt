add_library(slamdb_geometry
  align.cc
  camera.cc
  triangulation.cc
)
target_include_directories(slamdb_geometry PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_geometry PUBLIC slamdb_util Eigen3::Eigen)

# The camera test checks the Kannala-Brandt model against cv::fisheye (the
# library itself stays Eigen-only).
slamdb_add_test(geometry_test
  SOURCES align_test.cc camera_test.cc rigid3_test.cc
  LIBS slamdb_geometry opencv_core opencv_calib3d)

slamdb_add_test(triangulation_test
  SOURCES triangulation_test.cc
  LIBS slamdb_geometry)
