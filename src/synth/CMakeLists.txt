add_library(slamdb_synth
  compose.cc
  perturb.cc
  recamera.cc
  scene.cc
  sequence_lookup.cc
  synth_sequence.cc
  texture.cc
  warp.cc
)
target_include_directories(slamdb_synth PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_synth PUBLIC
  slamdb_io slamdb_geometry opencv_core opencv_imgproc opencv_imgcodecs)

slamdb_add_test(synth_test
  SOURCES compose_test.cc perturb_test.cc scene_test.cc warp_test.cc
  LIBS slamdb_synth opencv_features2d)
