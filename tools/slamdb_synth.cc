// Synthetic room sequence with exact ground truth; see src/app/synth_tool.h.
#include "app/synth_tool.h"

int main(int argc, char** argv) { return slamdb::RunSlamdbSynth(argc, argv); }
