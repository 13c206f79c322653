// The summary of a finished slamdb_run: completeness, map size, track
// time statistics, where the time went, and ATE/RPE against ground truth.
// Shared by slamdb_run (printed and --summary-json) and slamdb_bench.
//
// Thread safety: plain values and pure functions.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "app/slam_system.h"
#include "db/database.h"
#include "eval/trajectory_eval.h"
#include "util/json.h"
#include "util/process_stats.h"
#include "util/string_util.h"

namespace slamdb {

struct RunSummary {
  int64_t frames = 0, tracked = 0, recovered = 0, lost = 0;
  std::optional<double> online_tcr, overall_tcr;
  // Maps made (initializations, loaded maps), and left at the end: those not
  // merged into another.
  int64_t maps = 0, maps_at_end = 0, merges = 0, keyframes = 0, map_points = 0;
  std::optional<double> mean_track_ms, median_track_ms, p95_track_ms;
  // Mean track time over the first and the last tenth of the frames (does
  // the cost grow with the map?).
  std::optional<double> first10_track_ms, last10_track_ms;
  double wall_s = 0;
  std::optional<double> ate_rmse_m, rpe_trans_rmse_m, scale;
  // ATE of the tracked and of the recovered frames alone (same alignment).
  std::optional<double> ate_tracked_rmse_m, ate_recovered_rmse_m;
  // Window scales and 1-s stretches under one alignment (with ground truth).
  std::optional<ScaleConsistency> consistency;
  StageTimes stages;
  // The camera the run used (the database's) and where it came from: "FILE",
  // "guessed", "guessed, self-calibrated", "FILE, self-calibrated".
  std::optional<Camera> camera;
  std::string camera_origin;
  // What the run cost the machine (MeasureRunResources; nullopt where /proc
  // or the file could not be read): the peak resident memory of the process,
  // the database's bytes at the end (file plus -wal), the bytes written to
  // storage (/proc/self/io write_bytes, counted when a page is dirtied).
  std::optional<int64_t> peak_rss_bytes, db_bytes, write_bytes;
};

// The summary of a finished run from its database (`rows` are its frames);
// ATE/RPE when `gt` is given.
RunSummary SummarizeRun(const Database& db, const std::vector<FrameRow>& rows,
                        double wall_s, const StageTimes& stages,
                        const std::vector<GroundTruthPose>* gt);

// Sets the resource figures of `s` at the end of a run: the peak RSS (since
// the process started, or since the last ResetPeakRss), the size of the
// database `db_path` (closed, so its -wal is checkpointed), and the storage
// writes since `io_at_start` (nullptr: since the process started).
void MeasureRunResources(const std::string& db_path, const ProcessIo* io_at_start,
                         RunSummary* s);

// slamdb_run's --summary-json document.
std::string RunSummaryJson(const RunSummary& s);
// Its fields, into an object `json` has open (slamdb_bench's runs).
void WriteRunSummaryFields(const RunSummary& s, JsonWriter* json);

// slamdb_run's human summary, to stdout.
void PrintRunSummary(const RunSummary& s);

}  // namespace slamdb
