// A long sequence composed of ranges of a real one; see src/app/compose_tool.h.
#include "app/compose_tool.h"

int main(int argc, char** argv) { return slamdb::RunSlamdbCompose(argc, argv); }
