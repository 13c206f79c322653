// Perturbed copy of a sequence; see src/app/perturb_tool.h.
#include "app/perturb_tool.h"

int main(int argc, char** argv) { return slamdb::RunSlamdbPerturb(argc, argv); }
