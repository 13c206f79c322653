// slamdb_bench's cost figures of a run, and the same figures from another
// build's slamdb_run (--baseline-bin DIR) run as a child process on the same
// sequence, so that one bench run compares this build with an older one.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "app/run_summary.h"

namespace slamdb {

// Per-frame cost and the accuracy beside it. Times are ms per frame (track
// time as the ledger has it: extraction plus tracking); the writer's share is
// of the track time; nullopt where the run did not give the figure.
struct BenchCost {
  int64_t frames = 0;
  std::optional<double> online_tcr, overall_tcr, ate_m, window_scale_ratio;
  std::optional<double> mean_track_ms, p95_track_ms, extract_ms, db_write_ms;
  std::optional<double> db_write_share, write_kb_per_frame, peak_rss_mb;
};

BenchCost CostOfSummary(const RunSummary& s);

// num / den; nullopt when either is missing or den is not positive.
std::optional<double> OptionalRatio(std::optional<double> num, std::optional<double> den);

// Reads what WriteRunSummaryFields wrote (slamdb_run --summary-json). Throws
// InputError naming the file when it cannot be read or has no "frames".
BenchCost ReadSummaryJsonCost(const std::string& path);

// One run of BIN_DIR/slamdb_run.
struct BaselineRunSpec {
  std::string bin_dir;
  std::string dataset_dir;
  std::string groundtruth;  // Empty: none.
  std::string config_path;  // Empty: the build's defaults.
  std::string mode;         // "sequential", "threaded" or "realtime".
  bool recovery = true;
  size_t max_frames = 0;    // 0: all.
  std::string out_prefix;   // Writes OUT.db, OUT.json and OUT.log.
};

// The slamdb_run of `bin_dir`; throws InputError when there is none.
std::string BaselineProgram(const std::string& bin_dir);

// Runs it (replacing earlier outputs of the same prefix) and reads its summary.
// Throws InputError "baseline slamdb_run failed (exit code N); see OUT.log".
BenchCost RunBaseline(const BaselineRunSpec& spec);

}  // namespace slamdb
