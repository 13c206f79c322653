// Cross-checks a run against COLMAP; see src/app/colmap_check_tool.h.
#include "app/colmap_check_tool.h"

int main(int argc, char** argv) { return slamdb::RunSlamdbColmapCheck(argc, argv); }
