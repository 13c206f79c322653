#include "app/estimate_io.h"

#include "db/database.h"
#include "io/trajectory.h"
#include "util/check.h"
#include "util/output_path.h"

namespace slamdb {

namespace {
void RequireFile(const std::string& path) {
  if (!PathExists(path)) throw InputError(path + ": no such file");
}
}  // namespace

Estimate ReadDatabaseEstimate(const std::string& path) {
  RequireFile(path);
  const Database db(path, Database::Mode::kReadOnly);
  return EstimateFromFrameRows(db.ReadFrames(), path);
}

Estimate EstimateFromFrameRows(const std::vector<FrameRow>& rows,
                               const std::string& path) {
  Estimate est;
  est.kind = "db";
  est.path = path;
  std::vector<FrameStatus> statuses;
  for (const FrameRow& row : rows) {
    statuses.push_back(row.status);
    if (!row.cam_from_world) continue;
    EvalPose pose;
    pose.timestamp = row.timestamp;
    pose.world_from_cam = row.cam_from_world->Inverse();
    pose.map_id = row.map_id;
    pose.status = row.status;
    est.poses.push_back(pose);
    est.frame_ids.push_back(row.frame_id);
  }
  est.frames = static_cast<int64_t>(statuses.size());
  est.tcr = ComputeTcr(statuses);
  return est;
}

Estimate ReadTrajectoryEstimate(const std::string& path) {
  RequireFile(path);
  Estimate est;
  est.kind = "trajectory";
  est.path = path;
  for (const StampedPose& p : ReadTumTrajectory(path)) {
    EvalPose pose;
    pose.timestamp = p.timestamp;
    pose.world_from_cam = p.world_from_cam;
    est.poses.push_back(pose);  // One map (0), all tracked.
  }
  est.frames = static_cast<int64_t>(est.poses.size());
  return est;
}

std::vector<GroundTruthPose> ReadGroundTruth(const std::string& path) {
  RequireFile(path);
  std::vector<GroundTruthPose> gt;
  for (const StampedPose& p : ReadTumTrajectory(path)) {
    gt.push_back({p.timestamp, p.world_from_cam});
  }
  if (gt.empty()) throw InputError(path + ": no poses in the ground truth");
  return gt;
}

}  // namespace slamdb
