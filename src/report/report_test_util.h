// Helpers for the report layer's unit tests: a synthetic run (frame rows with
// statuses given by a pattern, poses on a known trajectory, events, maps,
// points) and its evaluation, made as app/estimate_io.h and slamdb_eval make
// it and SummarizeRun summarizes it (not linked here: app is above this
// layer).
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "eval/trajectory_eval.h"
#include "report/report_model.h"

namespace slamdb {
namespace test {

// The ground-truth camera position of frame i (a non-planar curve).
inline Eigen::Vector3d TruePosition(int i) {
  const double t = 0.1 * i;
  return {2.0 * std::cos(t), 1.5 * std::sin(t), 0.3 * t + 0.1 * std::sin(3 * t)};
}

inline Rigid3d TrueWorldFromCam(int i) {
  return Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(0.05 * i, Eigen::Vector3d(0, 0, 1))),
                 TruePosition(i));
}

inline double FrameTime(int i) { return 100.0 + i / 30.0; }

// The ground-truth position of the p-th point created by frame i.
inline Eigen::Vector3d TruePointPosition(int i, int p) {
  return TruePosition(i) + Eigen::Vector3d(0.2 * p, 1.0, 0.5 + 0.1 * i);
}

// Maps the ground-truth world into a run's map frame.
inline Sim3d MapFromWorld() {
  Sim3d s;
  s.scale = 0.4;
  s.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  s.translation = Eigen::Vector3d(0.5, -1.0, 2.0);
  return s;
}

// One row per character of `pattern`: 'T' tracked, 'R' recovered, 'L' lost,
// 'U' unrecoverable. Posed frames get the exact pose in map 0 (seen through
// MapFromWorld()); every fifth posed frame is a keyframe. An init event at the
// first tracked frame; two points created per keyframe, one of them culled,
// at TruePointPosition (seen through MapFromWorld()).
// Map 0 is the one map at the end (maps_at_end; its counts are not filled).
// Scale drift: from frame `drift_from` on, the map's scale is `drift` times
// MapFromWorld()'s (a jump of the estimate's scale, as a monocular run
// shows it; frames and points alike).
inline ReportSource MakeSource(const std::string& pattern, double drift = 1,
                               size_t drift_from = std::string::npos) {
  ReportSource s;
  s.db_path = "run.db";
  bool initialized = false;
  for (size_t k = 0; k < pattern.size(); ++k) {
    const int i = static_cast<int>(k);
    Sim3d map_from_world = MapFromWorld();
    if (k >= drift_from) map_from_world.scale *= drift;
    FrameRow row;
    row.frame_id = i;
    row.timestamp = FrameTime(i);
    row.image_path = "images/" + std::to_string(i) + ".png";
    row.num_keypoints = 500;
    row.num_matched_points = 100 + i;
    row.track_ms = 10.0 + (i % 4);
    switch (pattern[k]) {
      case 'T':
        row.status = FrameStatus::kTracked;
        break;
      case 'R':
        row.status = FrameStatus::kRecovered;
        row.lost_reason = FailureReason::kTooFewMatches;
        row.recover_ms = 2.0 + (i % 3);
        break;
      case 'L':
        row.status = FrameStatus::kLost;
        row.reason = FailureReason::kTooFewMatches;
        row.num_matched_points = 5;
        break;
      default:
        row.status = FrameStatus::kUnrecoverable;
        row.reason = FailureReason::kPnpFailed;
        row.lost_reason = FailureReason::kTrackingFailed;
        row.recover_ms = 1.0;
        break;
    }
    if (row.status == FrameStatus::kTracked || row.status == FrameStatus::kRecovered) {
      row.map_id = 0;
      const Rigid3d world_from_cam = TrueWorldFromCam(i);
      const Rigid3d map_from_cam(map_from_world.rotation * world_from_cam.rotation,
                                 map_from_world * world_from_cam.translation);
      row.cam_from_world = map_from_cam.Inverse();
      row.is_keyframe = i % 5 == 0;
      if (row.status == FrameStatus::kTracked && !initialized) {
        initialized = true;
        s.events.push_back({EventType::kInit, i, 0, "first map"});
        s.maps.push_back({0, i, MapReason::kInit});
        s.maps_at_end.push_back({0, i, MapReason::kInit});
      }
      if (row.is_keyframe) {
        for (int p = 0; p < 2; ++p) {
          MapPointRecord point;
          point.point_id = static_cast<point3d_t>(s.points.size());
          point.map_id = 0;
          point.created_frame_id = i;
          point.culled = p == 1;
          point.position = map_from_world * TruePointPosition(i, p);
          s.points.push_back(point);
        }
      }
    }
    s.frames.push_back(row);
  }
  return s;
}

// As EstimateFromFrameRows + EvaluateTrajectory (when `ground_truth`).
inline ReportEvaluation MakeEvaluation(const ReportSource& source, bool ground_truth) {
  ReportEvaluation e;
  std::vector<FrameStatus> statuses;
  for (const FrameRow& row : source.frames) {
    statuses.push_back(row.status);
    if (!row.cam_from_world) continue;
    EvalPose pose;
    pose.timestamp = row.timestamp;
    pose.world_from_cam = row.cam_from_world->Inverse();
    pose.map_id = row.map_id;
    pose.status = row.status;
    e.poses.push_back(pose);
  }
  e.tcr = ComputeTcr(statuses);
  e.summary.maps = static_cast<int64_t>(source.maps.size());
  double track_ms = 0;
  for (const FrameRow& row : source.frames) {
    e.summary.keyframes += row.is_keyframe;
    track_ms += *row.track_ms;
  }
  for (const MapPointRecord& p : source.points) e.summary.map_points += !p.culled;
  if (!source.frames.empty()) e.summary.mean_track_ms = track_ms / source.frames.size();
  if (ground_truth) {
    e.ground_truth_path = "gt.txt";
    // Ground truth a little longer than the run on both ends.
    for (int i = -10; i < static_cast<int>(source.frames.size()) + 10; ++i) {
      e.ground_truth.push_back({FrameTime(i), TrueWorldFromCam(i)});
    }
    e.trajectory = EvaluateTrajectory(e.poses, e.ground_truth, e.options);
  }
  return e;
}

}  // namespace test
}  // namespace slamdb
