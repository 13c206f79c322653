// slamdb_eval: accuracy (ATE, RPE) and completeness (TCR) of a run against a
// TUM ground-truth trajectory. The estimate is a slamdb database (every frame
// row: poses of tracked and recovered frames, TCR from the statuses, one
// alignment per map) or a TUM trajectory file (one map, no TCR).
//
//   slamdb_eval --gt GT.txt (--db RUN.db | --trajectory EST.txt) [--json]
//               [--se3] [--max-diff S] [--rpe-delta S]
//
// Prints a table, or with --json one object (keys listed in eval_tool.cc;
// null where a figure does not apply). Exit codes as RunTool: 1 for input
// errors (missing or malformed file, named in the one-line message), 2 for
// usage errors.
#pragma once

namespace slamdb {

int RunSlamdbEval(int argc, char** argv);

}  // namespace slamdb
