# Trajectory evaluation: association, ATE/RPE after per-map alignment, TCR.
# No database or file access: the tools feed it poses.
add_library(slamdb_eval
  associate.cc
  scale_consistency.cc
  trajectory_eval.cc
)
target_include_directories(slamdb_eval PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_eval PUBLIC slamdb_geometry slamdb_scene)

slamdb_add_test(eval_test
  SOURCES associate_test.cc scale_consistency_test.cc trajectory_eval_test.cc
  LIBS slamdb_eval)
