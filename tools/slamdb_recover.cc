// Re-runs recovery on a finished database; see src/app/recover_tool.h.
#include "app/recover_tool.h"

int main(int argc, char** argv) { return slamdb::RunSlamdbRecover(argc, argv); }
