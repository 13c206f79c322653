// Exports a run to COLMAP's formats; see src/app/export_tool.h.
#include "app/export_tool.h"

int main(int argc, char** argv) { return slamdb::RunSlamdbExportColmap(argc, argv); }
