// Reading the estimated trajectory of a run (a slamdb database or a TUM
// file) and a ground truth, for slamdb_eval and slamdb_run's summary.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "db/database.h"
#include "eval/trajectory_eval.h"
#include "util/json.h"

namespace slamdb {

// The estimated trajectory with what the input says about its frames.
struct Estimate {
  std::string kind;  // "db" or "trajectory".
  std::string path;
  int64_t frames = 0;
  std::vector<EvalPose> poses;
  // The frame of each pose (a database's rows; empty for a trajectory file).
  std::vector<frame_t> frame_ids;
  std::optional<TcrStats> tcr;  // Only a database knows the unposed frames.
  // A database's maps at the end of the run (merged ones left out), its map
  // merges and its loop events; nullopt for a trajectory file.
  std::optional<int64_t> maps_at_end, merges, loops;
};

// Every frame row with a pose (cam_from_world inverted to world_from_cam),
// its map and status, and the TCR of all rows. Throws InputError.
Estimate ReadDatabaseEstimate(const std::string& path);
// The same from frame rows already read from the database at `path`.
Estimate EstimateFromFrameRows(const std::vector<FrameRow>& rows,
                               const std::string& path);
// All poses of a TUM file, in map 0, as tracked. Throws InputError.
Estimate ReadTrajectoryEstimate(const std::string& path);
// Throws InputError for a missing, malformed or empty file.
std::vector<GroundTruthPose> ReadGroundTruth(const std::string& path);

// The scale-consistency figures (eval/scale_consistency.h) as JSON fields,
// the same keys in slamdb_eval --json, the run summary and the bench:
//   ate_global_rmse_m, global_scale, window_poses, window_scale_min,
//   window_scale_max, window_scale_ratio, stretch_s, stretches,
//   displacement_rmse_m, short_stretch_share, and with `windows` the array
//   window_scales [{first_time_s, last_time_s, poses, scale}] (the summary
//   JSON stays flat without it).
void WriteConsistencyFields(const ScaleConsistency& c,
                            const TrajectoryEvalOptions& options, bool windows,
                            JsonWriter* w);

// The same in two lines of text, each led by a 15-character label.
std::string ConsistencyText(const ScaleConsistency& c,
                            const TrajectoryEvalOptions& options);

}  // namespace slamdb
