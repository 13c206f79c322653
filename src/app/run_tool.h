// slamdb_run: monocular SLAM over a dataset, every frame into the database.
//
//   slamdb_run --dataset DIR [--camera FILE] [--config FILE] --db OUT.db
//              [--trajectory OUT.txt] [--gt FILE] [--summary-json FILE]
//              [--sequential] [--realtime] [--no-recovery]
//              [--recovery-policy N|unlimited] [--fps F]
//              [--max-frames N] [--overwrite]
//
// Writes the database (one row per input frame), optionally a TUM trajectory
// of every posed frame (OUT.txt) and of the keyframes (OUT_keyframes.txt),
// and prints a summary (with ATE/RPE when --gt is given). Every input is
// checked before any output is created; outputs appear only when complete.
#pragma once

namespace slamdb {

int RunSlamdbRun(int argc, char** argv);

}  // namespace slamdb
