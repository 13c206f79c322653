#include "app/bench_tool.h"

int main(int argc, char** argv) { return slamdb::RunSlamdbBench(argc, argv); }
