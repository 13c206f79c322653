# slamdb_run end to end on the shipped sample and the real sequences.
slamdb_add_test(run_test
  LABELS integration real_data
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/run_test.cc
  LIBS slamdb_db)
add_dependencies(run_test slamdb_run_tool slamdb_recover_tool slamdb_perturb_tool)

# slamdb_run --map: localizing a new sequence in an earlier run's map.
slamdb_add_test(map_reuse_test
  LABELS integration real_data
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/map_reuse_test.cc
  LIBS slamdb_app)
add_dependencies(map_reuse_test slamdb_run_tool slamdb_export_colmap_tool)

# Map merging end to end on a synthetic room with a jump (slamdb_synth,
# slamdb_compose, slamdb_run).
slamdb_add_test(map_merge_test
  LABELS integration
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/map_merge_test.cc
  LIBS slamdb_db slamdb_util)
add_dependencies(map_merge_test slamdb_run_tool slamdb_synth_tool slamdb_compose_tool)

# Loop closing end to end on a synthetic room circled twice (slamdb_synth,
# slamdb_run with and without loop correction).
slamdb_add_test(loop_closing_test
  LABELS integration
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/loop_closing_test.cc
  LIBS slamdb_db slamdb_io slamdb_geometry slamdb_util)
add_dependencies(loop_closing_test slamdb_run_tool slamdb_synth_tool)

# Video files as datasets, with and without a camera file (issue 19).
slamdb_add_test(video_test
  LABELS integration real_data
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/video_test.cc
  LIBS slamdb_db slamdb_io slamdb_util ${OpenCV_LIBS})
add_dependencies(video_test slamdb_run_tool slamdb_report_tool slamdb_export_colmap_tool
  slamdb_perturb_tool slamdb_compose_tool)

# The fisheye camera model on a re-rendered real sequence (issue 19).
slamdb_add_test(fisheye_test
  LABELS integration real_data
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fisheye_test.cc
  LIBS slamdb_db slamdb_util)
add_dependencies(fisheye_test slamdb_run_tool slamdb_perturb_tool slamdb_export_colmap_tool)
