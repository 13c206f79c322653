// Self-calibration from a finished run; see src/app/calibrate_tool.h.
#include "app/calibrate_tool.h"

int main(int argc, char** argv) { return slamdb::RunSlamdbCalibrate(argc, argv); }
