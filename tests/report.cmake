# slamdb_report end to end: runs of a perturbed sample (and of a perturbed
# real sequence when SLAMDB_SHARED_DATA_DIR has it) with and without recovery,
# the report's figures against slamdb_eval's, and the page in headless
# Chromium (the chromium binary found here; those parts skip when absent):
# no console error, drawn content in the screenshot, elements counted in the
# DOM after the scripts ran. Plus the tool's user errors.
find_program(SLAMDB_CHROMIUM_EXECUTABLE NAMES chromium chromium-browser)
if(SLAMDB_CHROMIUM_EXECUTABLE)
  set(SLAMDB_CHROMIUM_FOR_TESTS ${SLAMDB_CHROMIUM_EXECUTABLE})
else()
  set(SLAMDB_CHROMIUM_FOR_TESTS "")
endif()
slamdb_add_test(report_tool_test
  LABELS integration real_data external
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/report_test.cc
  LIBS slamdb_report opencv_core opencv_imgcodecs)
target_compile_definitions(report_tool_test PRIVATE
    SLAMDB_CHROMIUM="${SLAMDB_CHROMIUM_FOR_TESTS}")
add_dependencies(report_tool_test slamdb_run_tool slamdb_perturb_tool slamdb_eval_tool
                 slamdb_report_tool)
