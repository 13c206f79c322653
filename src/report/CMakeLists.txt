# The report of a run (slamdb_report): its data model, built from a database
# and the evaluation the tools compute (eval), and the self-contained HTML page
# with inline SVG plots.
add_library(slamdb_report
  html_report.cc
  report_model.cc
)
target_include_directories(slamdb_report PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_report PUBLIC slamdb_db slamdb_eval slamdb_geometry slamdb_util)

slamdb_add_test(report_test
  SOURCES html_report_test.cc report_model_test.cc
  LIBS slamdb_report)
