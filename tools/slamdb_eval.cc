// Trajectory evaluation of a slamdb run; see src/app/eval_tool.h.
#include "app/eval_tool.h"

int main(int argc, char** argv) { return slamdb::RunSlamdbEval(argc, argv); }
