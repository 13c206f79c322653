#include "app/matrix_tool.h"

int main(int argc, char** argv) { return slamdb::RunSlamdbMatrix(argc, argv); }
