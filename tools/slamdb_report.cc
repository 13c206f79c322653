// The HTML report of one or more runs; see src/app/report_tool.h.
#include "app/report_tool.h"

int main(int argc, char** argv) { return slamdb::RunSlamdbReport(argc, argv); }
