#include "app/run_tool.h"

int main(int argc, char** argv) { return slamdb::RunSlamdbRun(argc, argv); }
