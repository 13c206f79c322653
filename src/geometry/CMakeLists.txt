add_library(slamdb_geometry
  align.cc
  camera.cc
  triangulation.cc
)
target_include_directories(slamdb_geometry PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_geometry PUBLIC slamdb_util Eigen3::Eigen)

slamdb_add_test(geometry_test
  SOURCES align_test.cc camera_test.cc rigid3_test.cc
  LIBS slamdb_geometry)

slamdb_add_test(triangulation_test
  SOURCES triangulation_test.cc
  LIBS slamdb_geometry)
