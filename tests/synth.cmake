# slamdb_synth and slamdb_perturb end to end: the built tools on their own
# synthetic sequences and on a real one (SLAMDB_SHARED_DATA_DIR, skipped when
# absent).
slamdb_add_test(synth_tools_test
  LABELS integration real_data
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/synth_tools_test.cc
  LIBS slamdb_synth)
add_dependencies(synth_tools_test slamdb_synth_tool slamdb_perturb_tool)

# The shipped demo sequence equals a fresh render.
slamdb_add_test(data_sample_test
  LABELS integration
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/data_sample_test.cc
  LIBS slamdb_util)
add_dependencies(data_sample_test slamdb_synth_tool)

# slamdb_compose end to end on a small slamdb_synth sequence.
slamdb_add_test(compose_tool_test
  LABELS integration
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/compose_tool_test.cc
  LIBS slamdb_synth)
add_dependencies(compose_tool_test slamdb_compose_tool slamdb_synth_tool)
