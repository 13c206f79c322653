// Reading the estimated trajectory of a run (a slamdb database or a TUM
// file) and a ground truth, for slamdb_eval and slamdb_run's summary.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "db/database.h"
#include "eval/trajectory_eval.h"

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

}  // namespace slamdb
