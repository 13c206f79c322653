add_library(slamdb_geometry
  camera.cc
)
target_include_directories(slamdb_geometry PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_geometry PUBLIC slamdb_util Eigen3::Eigen)

slamdb_add_test(geometry_test
  SOURCES camera_test.cc rigid3_test.cc
  LIBS slamdb_geometry)
