#include "app/estimate_io.h"

#include <cstdio>

#include "db/database.h"
#include "io/trajectory.h"
#include "util/check.h"
#include "util/output_path.h"
#include "util/string_util.h"

namespace slamdb {

namespace {
void RequireFile(const std::string& path) {
  if (!PathExists(path)) throw InputError(path + ": no such file");
}
}  // namespace

Estimate ReadDatabaseEstimate(const std::string& path) {
  RequireFile(path);
  const Database db(path, Database::Mode::kReadOnly);
  Estimate est = EstimateFromFrameRows(db.ReadFrames(), path);
  est.maps_at_end = static_cast<int64_t>(db.ReadMapsAtEnd().size());
  est.merges = static_cast<int64_t>(db.ReadMapMerges().size());
  int64_t loops = 0;
  for (const EventRecord& e : db.ReadEvents()) loops += e.type == EventType::kLoop;
  est.loops = loops;
  return est;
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

void WriteConsistencyFields(const ScaleConsistency& c,
                            const TrajectoryEvalOptions& options, bool windows,
                            JsonWriter* json) {
  JsonWriter& w = *json;
  w.Field("ate_global_rmse_m", c.ate_rmse)
      .Field("global_scale",
             c.gt_from_estimate ? std::optional<double>(c.gt_from_estimate->scale)
                                : std::nullopt)
      .Field("window_poses", options.window_poses)
      .Field("window_scale_min", c.min_window_scale)
      .Field("window_scale_max", c.max_window_scale)
      .Field("window_scale_ratio", c.scale_ratio)
      .Field("stretch_s", options.stretch_seconds)
      .Field("stretches", c.stretches)
      .Field("displacement_rmse_m", c.displacement_rmse)
      .Field("short_stretch_share", c.short_stretch_share);
  if (!windows) return;
  w.Key("window_scales").BeginArray();
  for (const WindowScale& window : c.windows) {
    w.BeginObject()
        .Field("first_time_s", window.start_time)
        .Field("last_time_s", window.end_time)
        .Field("poses", window.poses)
        .Field("scale", window.scale)
        .EndObject();
  }
  w.EndArray();
}

std::string ConsistencyText(const ScaleConsistency& c,
                            const TrajectoryEvalOptions& options) {
  char line[512];
  std::snprintf(line, sizeof(line),
                "%-15sATE %s m under one Sim(3) over all maps; window scale "
                "min %s max %s, max/min %s (%zu windows of %zu poses)\n",
                "consistency", FormatOptional("%.4f", c.ate_rmse).c_str(),
                FormatOptional("%.4g", c.min_window_scale).c_str(),
                FormatOptional("%.4g", c.max_window_scale).c_str(),
                FormatOptional("%.2f", c.scale_ratio).c_str(), c.windows.size(),
                options.window_poses);
  std::string text = line;
  const std::optional<double> short_pct =
      c.short_stretch_share ? std::optional<double>(100 * *c.short_stretch_share)
                            : std::nullopt;
  std::snprintf(line, sizeof(line),
                "%-15sdisplacement error rmse %s m over %.3g s (%zu stretches); "
                "%s%% of them under half the true displacement\n",
                "stretches", FormatOptional("%.4f", c.displacement_rmse).c_str(),
                options.stretch_seconds, c.stretches,
                FormatOptional("%.1f", short_pct).c_str());
  return text + line;
}

}  // namespace slamdb
