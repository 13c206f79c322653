# slamdb_vocab end to end: training on the project's own images, and the
# errors a user can cause (missing or empty folder, corrupt image, options).
slamdb_add_test(vocab_tool_test
  LABELS integration
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/vocab_tool_test.cc
  LIBS slamdb_place slamdb_util)
add_dependencies(vocab_tool_test slamdb_vocab_tool)
