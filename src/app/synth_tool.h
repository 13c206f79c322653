// slamdb_synth: renders a synthetic room sequence with exact ground truth in
// the ../shared/data layout (see src/synth/synth_sequence.h).
//
//   slamdb_synth --out DIR [--frames N=300] [--width 640] [--height 480]
//                [--fps 30] [--distortion] [--seed S=0] [--overwrite]
//
// The output folder appears only when complete (also on Ctrl-C). Exit codes
// as RunTool: 1 for input errors (existing DIR, missing parent folder),
// 2 for usage errors.
#pragma once

namespace slamdb {

int RunSlamdbSynth(int argc, char** argv);

// Shared by slamdb_synth and slamdb_perturb: SIGINT/SIGTERM set a flag
// (installed once); ThrowIfInterrupted() throws InputError("interrupted")
// after one arrived, so ScopedOutput's destructor removes partial output.
void InstallInterruptHandlers();
void ThrowIfInterrupted();

}  // namespace slamdb
