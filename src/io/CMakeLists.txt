add_library(slamdb_io
  camera_file.cc
  dataset.cc
  image.cc
  image_prefetch.cc
  trajectory.cc
  video.cc
)
target_include_directories(slamdb_io PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_io PUBLIC
  slamdb_geometry slamdb_util opencv_core opencv_imgcodecs opencv_imgproc opencv_videoio)

slamdb_add_test(io_test
  SOURCES camera_file_test.cc dataset_test.cc image_test.cc trajectory_test.cc video_test.cc
    image_prefetch_test.cc
  LIBS slamdb_io)
