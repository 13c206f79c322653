# docs/tools_reference.md against the built tools' --help: fails, with the
# diff and the command that regenerates it, when a flag or its help changed
# and the reference was not regenerated. Runs each tool with --help only.
add_test(NAME tools_reference_up_to_date
  COMMAND bash ${PROJECT_SOURCE_DIR}/tools/gen_tools_reference.sh --check ${CMAKE_BINARY_DIR})
set_tests_properties(tools_reference_up_to_date PROPERTIES LABELS unit)
