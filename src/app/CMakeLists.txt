# Wiring for the tools: command-line plumbing, configuration, and each tool's
# main logic (tools/<name>.cc only calls RunSlamdb<Name>(argc, argv)).
add_library(slamdb_app
  bench_baseline.cc
  bench_tool.cc
  calibrate_tool.cc
  cli.cc
  colmap_check_tool.cc
  compose_tool.cc
  config.cc
  db_bench_tool.cc
  estimate_io.cc
  eval_tool.cc
  export_tool.cc
  frame_pose_links.cc
  merged_maps.cc
  map_loader.cc
  matrix_tool.cc
  perturb_tool.cc
  recover_tool.cc
  recovery_scheduler.cc
  report_tool.cc
  robustness_matrix.cc
  run_sequence.cc
  run_summary.cc
  run_tool.cc
  self_calibration.cc
  slam_system.cc
  synth_tool.cc
  vocab_tool.cc
  walk_triangulator.cc
)
target_include_directories(slamdb_app PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_app PUBLIC slamdb_db slamdb_eval slamdb_export slamdb_io slamdb_mapping slamdb_recovery
  slamdb_place slamdb_report slamdb_synth slamdb_tracking)
# CLI11 only in cli.cc: the tools' headers see ArgParser, not CLI::App.
target_link_libraries(slamdb_app PRIVATE CLI11::CLI11)
target_compile_definitions(slamdb_app PRIVATE SLAMDB_VERSION="${PROJECT_VERSION}")

slamdb_add_test(app_test
  SOURCES cli_test.cc config_test.cc frame_pose_links_test.cc merged_maps_test.cc
    recovery_scheduler_test.cc robustness_matrix_test.cc run_summary_test.cc
    self_calibration_test.cc
  LIBS slamdb_app)
