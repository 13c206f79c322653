// Database write benchmark; see src/app/db_bench_tool.h.
#include "app/db_bench_tool.h"

int main(int argc, char** argv) { return slamdb::RunSlamdbDbBench(argc, argv); }
