#include "report/report_model.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <map>
#include <set>
#include <utility>

#include "eval/associate.h"
#include "util/check.h"

namespace slamdb {
namespace {

bool IsPosed(FrameStatus s) {
  return s == FrameStatus::kTracked || s == FrameStatus::kRecovered;
}

std::optional<double> Mean(const std::vector<double>& values) {
  if (values.empty()) return std::nullopt;
  double sum = 0;
  for (double v : values) sum += v;
  return sum / static_cast<double>(values.size());
}

// Index of the map in the evaluation's per-map list, or nullptr.
const MapEval* FindMapEval(const std::optional<TrajectoryEval>& eval,
                           map_t map_id) {
  if (!eval) return nullptr;
  for (const MapEval& m : eval->maps) {
    if (m.map_id == map_id) return &m;
  }
  return nullptr;
}

// The event that ended a stretch whose last frame is `last` (frames[i] is
// the frame after it, when there is one).
std::string EndedBy(frame_t last, const std::vector<ReportFrame>& frames, size_t i,
                    const std::vector<EventRecord>& events) {
  const frame_t next = last + 1;
  for (const EventRecord& e : events) {
    if (e.frame_id != next) continue;
    if (e.type == EventType::kInit || e.type == EventType::kReinit ||
        e.type == EventType::kRelocalization || e.type == EventType::kResume) {
      return std::string(ToString(e.type)) + " at frame " +
             std::to_string(next);
    }
  }
  if (i >= frames.size() || frames[i].frame_id != next) return "end of run";
  // The reference frame of a later (re)initialization is tracked once that
  // map is made.
  for (const EventRecord& e : events) {
    if ((e.type == EventType::kInit || e.type == EventType::kReinit) &&
        e.map_id == frames[i].map_id && e.map_id != kInvalidMapId && e.frame_id > next) {
      return std::string(ToString(e.type)) + " at frame " + std::to_string(e.frame_id) +
             " (frame " + std::to_string(next) + " its reference frame)";
    }
  }
  return "tracked again at frame " + std::to_string(next);
}

// The evaluation's windows with the frames they span. The consistency pairs
// are eval.matches in order (both by estimate timestamp), so a window's pose
// k is match k; frame_of_pose maps an estimate index to its frame.
std::vector<ReportWindowScale> WindowScales(const TrajectoryEval& eval,
                                            const std::vector<size_t>& frame_of_pose,
                                            const std::vector<ReportFrame>& frames) {
  const ScaleConsistency& c = eval.consistency;
  std::vector<ReportWindowScale> out;
  const auto frame_of_match = [&](size_t k, double timestamp) {
    const ReportFrame& f = frames.at(frame_of_pose.at(eval.matches.at(k).estimate_index));
    THROW_CHECK_MSG(f.timestamp == timestamp, "window pose " << k << " is not frame "
                                                             << f.frame_id);
    return f.frame_id;
  };
  for (const WindowScale& w : c.windows) {
    THROW_CHECK_GT(w.poses, 0u);
    ReportWindowScale r;
    r.first_frame = frame_of_match(w.first, w.start_time);
    r.last_frame = frame_of_match(w.first + w.poses - 1, w.end_time);
    r.start_time = w.start_time;
    r.end_time = w.end_time;
    r.poses = w.poses;
    r.scale = w.scale;
    if (w.scale && c.gt_from_estimate && c.gt_from_estimate->scale > 0) {
      r.relative_scale = *w.scale / c.gt_from_estimate->scale;
    }
    out.push_back(r);
  }
  return out;
}

}  // namespace

const char* ToString(PlotPosition p) {
  switch (p) {
    case PlotPosition::kNone:
      return "none";
    case PlotPosition::kAligned:
      return "aligned";
    case PlotPosition::kEstimate:
      return "estimate";
    case PlotPosition::kGroundTruth:
      return "ground_truth";
  }
  return "?";
}

FailureReason TrackerReason(const ReportFrame& frame) {
  if (frame.status == FrameStatus::kTracked) return FailureReason::kNone;
  return frame.lost_reason != FailureReason::kNone ? frame.lost_reason
                                                   : frame.reason;
}

ReportSource ReadReportSource(const Database& db) {
  ReportSource s;
  s.db_path = db.path();
  s.run = db.ReadRun();
  s.frames = db.ReadFrames();
  s.events = db.ReadEvents();
  s.maps = db.ReadMaps();
  s.points = db.ReadMapPoints();
  s.merges = db.ReadMapMerges();
  s.maps_at_end = db.ReadMapsAtEnd();
  return s;
}

ReportFigures ComputeReportFigures(const ReportSource& source,
                                   const ReportEvaluation& evaluation) {
  ReportFigures f;
  f.frames = evaluation.tcr.frames;
  f.tracked = evaluation.tcr.tracked;
  f.recovered = evaluation.tcr.recovered;
  f.untracked = f.frames - f.tracked - f.recovered;
  f.online_tcr = evaluation.tcr.online_tcr;
  f.overall_tcr = evaluation.tcr.overall_tcr;
  if (const std::optional<TrajectoryEval>& r = evaluation.trajectory) {
    f.matched = r->matched;
    if (r->ate) f.ate_rmse_m = r->ate->rmse;
    if (r->ate_tracked) f.ate_tracked_rmse_m = r->ate_tracked->rmse;
    if (r->ate_recovered) f.ate_recovered_rmse_m = r->ate_recovered->rmse;
    if (r->rpe) {
      f.rpe_trans_rmse_m = r->rpe->trans_rmse;
      f.rpe_rot_rmse_deg = r->rpe->rot_rmse_deg;
    }
    f.scale = r->scale;
    const ScaleConsistency& c = r->consistency;
    if (c.gt_from_estimate) f.global_scale = c.gt_from_estimate->scale;
    f.window_scale_min = c.min_window_scale;
    f.window_scale_max = c.max_window_scale;
    f.window_scale_ratio = c.scale_ratio;
    f.displacement_rmse_m = c.displacement_rmse;
    f.stretches = c.stretches;
    f.counted_stretches = c.counted_stretches;
    f.short_stretches = c.short_stretches;
    f.short_stretch_share = c.short_stretch_share;
  }
  f.maps = evaluation.summary.maps;
  f.keyframes = evaluation.summary.keyframes;
  f.map_points = evaluation.summary.map_points;
  f.mean_track_ms = evaluation.summary.mean_track_ms;
  std::vector<double> recover_ms;
  for (const FrameRow& row : source.frames) {
    f.unrecoverable += row.status == FrameStatus::kUnrecoverable;
    if (row.recover_ms) recover_ms.push_back(*row.recover_ms);
  }
  f.mean_recover_ms = Mean(recover_ms);
  f.recover_frames = static_cast<int64_t>(recover_ms.size());
  f.maps_at_end = static_cast<int64_t>(source.maps_at_end.size());
  f.merges = source.merges;
  return f;
}

std::vector<LossStretch> FindLossStretches(
    const std::vector<ReportFrame>& frames,
    const std::vector<EventRecord>& events) {
  std::vector<LossStretch> stretches;
  std::vector<size_t> after;  // Index of the frame after each stretch.
  std::set<FailureReason> reasons;
  for (size_t i = 0; i < frames.size(); ++i) {
    const ReportFrame& f = frames[i];
    if (f.status == FrameStatus::kTracked) continue;
    const bool extends = !stretches.empty() &&
                         stretches.back().last + 1 == f.frame_id &&
                         i > 0 && frames[i - 1].status != FrameStatus::kTracked;
    if (!extends) {
      if (!stretches.empty()) {
        stretches.back().tracker_reasons.assign(reasons.begin(), reasons.end());
      }
      reasons.clear();
      stretches.emplace_back();
      stretches.back().first = f.frame_id;
    }
    LossStretch& s = stretches.back();
    after.resize(stretches.size());
    after.back() = i + 1;
    s.last = f.frame_id;
    ++s.frames;
    s.recovered += f.status == FrameStatus::kRecovered;
    s.unrecoverable += f.status == FrameStatus::kUnrecoverable;
    s.lost += f.status == FrameStatus::kLost;
    const FailureReason r = TrackerReason(f);
    if (r != FailureReason::kNone) reasons.insert(r);
  }
  if (!stretches.empty()) {
    stretches.back().tracker_reasons.assign(reasons.begin(), reasons.end());
  }
  for (size_t k = 0; k < stretches.size(); ++k) {
    stretches[k].ended_by = EndedBy(stretches[k].last, frames, after[k], events);
  }
  return stretches;
}

ReportPointCloud BuildReportPointCloud(const std::vector<MapPointRecord>& points,
                                       const std::optional<TrajectoryEval>& eval,
                                       size_t max_points) {
  ReportPointCloud cloud;
  std::vector<const MapPointRecord*> drawable;
  for (const MapPointRecord& p : points) {
    if (p.culled) continue;
    ++cloud.points;
    if (eval) {
      const MapEval* map = FindMapEval(eval, p.map_id);
      if (map == nullptr || !map->gt_from_estimate) continue;
    }
    drawable.push_back(&p);
  }
  std::sort(drawable.begin(), drawable.end(),
            [](const MapPointRecord* a, const MapPointRecord* b) {
              return a->point_id < b->point_id;
            });
  cloud.drawable = static_cast<int64_t>(drawable.size());
  const size_t n = drawable.size();
  const size_t shown = std::min(n, max_points);
  cloud.positions.reserve(shown);
  cloud.map_ids.reserve(shown);
  for (size_t k = 0; k < shown; ++k) {
    // Integer arithmetic: the same points on every platform.
    const MapPointRecord& p = *drawable[n <= max_points ? k : k * n / max_points];
    Eigen::Vector3d x = p.position;
    if (eval) x = *FindMapEval(eval, p.map_id)->gt_from_estimate * x;
    cloud.positions.push_back(x);
    cloud.map_ids.push_back(p.map_id);
  }
  return cloud;
}

ReportRun BuildReportRun(const ReportSource& source,
                         const ReportEvaluation& evaluation,
                         std::string label, size_t max_view_points) {
  const std::optional<TrajectoryEval>& eval = evaluation.trajectory;
  THROW_CHECK_MSG(eval.has_value() == !evaluation.ground_truth.empty(),
                  "an evaluation needs ground truth and vice versa");
  THROW_CHECK_EQ(evaluation.tcr.frames,
                 static_cast<int64_t>(source.frames.size()));
  ReportRun run;
  run.label = std::move(label);
  run.db_path = source.db_path;
  run.run = source.run;
  run.ground_truth_path = evaluation.ground_truth_path;
  run.options = evaluation.options;
  run.figures = ComputeReportFigures(source, evaluation);
  run.events = source.events;

  // Points created per frame id (all maps), and the kept ones.
  std::map<frame_t, std::pair<int64_t, int64_t>> created;
  for (const MapPointRecord& p : source.points) {
    auto& c = created[p.created_frame_id];
    ++c.first;
    c.second += !p.culled;
  }
  auto next_created = created.begin();
  int64_t points_created = 0, points_kept = 0;

  // Frames, with the estimate index of each posed one.
  std::vector<size_t> pose_of_frame(source.frames.size(), SIZE_MAX);
  size_t pose_index = 0;
  for (size_t i = 0; i < source.frames.size(); ++i) {
    const FrameRow& row = source.frames[i];
    ReportFrame f;
    f.frame_id = row.frame_id;
    f.timestamp = row.timestamp;
    f.status = row.status;
    f.reason = row.reason;
    f.lost_reason = row.lost_reason;
    f.map_id = row.map_id;
    f.num_matched_points = row.num_matched_points;
    f.track_ms = row.track_ms;
    f.recover_ms = row.recover_ms;
    f.is_keyframe = row.is_keyframe;
    while (next_created != created.end() && next_created->first <= row.frame_id) {
      points_created += next_created->second.first;
      points_kept += next_created->second.second;
      ++next_created;
    }
    f.points_created = points_created;
    f.points_kept = points_kept;
    if (row.cam_from_world) {
      THROW_CHECK_LT(pose_index, evaluation.poses.size());
      const EvalPose& pose = evaluation.poses[pose_index];
      THROW_CHECK_MSG(pose.timestamp == row.timestamp && pose.map_id == row.map_id,
                      "pose " << pose_index << " is not frame " << row.frame_id);
      pose_of_frame[i] = pose_index++;
      if (!eval) {
        f.position_source = PlotPosition::kEstimate;
        f.position = pose.world_from_cam.translation;
        f.rotation = pose.world_from_cam.rotation;
      }
    }
    run.frames.push_back(f);
  }
  THROW_CHECK_EQ(pose_index, evaluation.poses.size());

  if (eval) {
    const std::vector<GroundTruthPose>& gt = evaluation.ground_truth;
    // Posed frames: aligned estimate, or the ground truth they matched.
    std::vector<size_t> frame_of_pose(evaluation.poses.size(), SIZE_MAX);
    for (size_t i = 0; i < pose_of_frame.size(); ++i) {
      if (pose_of_frame[i] != SIZE_MAX) frame_of_pose[pose_of_frame[i]] = i;
    }
    run.window_scales = WindowScales(*eval, frame_of_pose, run.frames);
    std::vector<bool> matched(run.frames.size(), false);
    for (const MatchedPose& m : eval->matches) {
      const size_t i = frame_of_pose.at(m.estimate_index);
      ReportFrame& f = run.frames[i];
      matched[i] = true;
      f.ate_error = m.ate_error;
      const MapEval* map = FindMapEval(eval, f.map_id);
      if (map != nullptr && map->gt_from_estimate) {
        const Rigid3d& world_from_cam = evaluation.poses[m.estimate_index].world_from_cam;
        f.position_source = PlotPosition::kAligned;
        f.position = *map->gt_from_estimate * world_from_cam.translation;
        f.rotation = (map->gt_from_estimate->rotation * world_from_cam.rotation).normalized();
      } else {
        f.position_source = PlotPosition::kGroundTruth;
        f.position = gt.at(m.ground_truth_index).world_from_cam.translation;
        f.rotation = gt.at(m.ground_truth_index).world_from_cam.rotation;
      }
    }
    // Posed frames of an aligned map without a GT match: still drawable.
    for (size_t i = 0; i < run.frames.size(); ++i) {
      ReportFrame& f = run.frames[i];
      if (matched[i] || pose_of_frame[i] == SIZE_MAX) continue;
      const MapEval* map = FindMapEval(eval, f.map_id);
      if (map != nullptr && map->gt_from_estimate) {
        const Rigid3d& world_from_cam = evaluation.poses[pose_of_frame[i]].world_from_cam;
        f.position_source = PlotPosition::kAligned;
        f.position = *map->gt_from_estimate * world_from_cam.translation;
        f.rotation = (map->gt_from_estimate->rotation * world_from_cam.rotation).normalized();
      }
    }
    // Frames without a pose: at their ground-truth position.
    std::vector<size_t> unposed;
    std::vector<double> unposed_t, gt_t;
    for (size_t i = 0; i < run.frames.size(); ++i) {
      if (!IsPosed(run.frames[i].status)) {
        unposed.push_back(i);
        unposed_t.push_back(run.frames[i].timestamp);
      }
    }
    for (const GroundTruthPose& g : gt) gt_t.push_back(g.timestamp);
    for (const auto& [u, g] : AssociateTimestamps(
             unposed_t, gt_t, evaluation.options.max_time_difference)) {
      ReportFrame& f = run.frames[unposed[u]];
      f.position_source = PlotPosition::kGroundTruth;
      f.position = gt[g].world_from_cam.translation;
      f.rotation = gt[g].world_from_cam.rotation;
    }
    // The ground-truth path over the run's time span.
    if (!run.frames.empty()) {
      const double margin = evaluation.options.max_time_difference;
      const double t0 = run.frames.front().timestamp - margin;
      const double t1 = run.frames.back().timestamp + margin;
      std::vector<const GroundTruthPose*> span;
      for (const GroundTruthPose& g : gt) {
        if (g.timestamp >= t0 && g.timestamp <= t1) span.push_back(&g);
      }
      std::stable_sort(span.begin(), span.end(),
                       [](const GroundTruthPose* a, const GroundTruthPose* b) {
                         return a->timestamp < b->timestamp;
                       });
      for (const GroundTruthPose* g : span) {
        run.ground_truth_positions.push_back(g->world_from_cam.translation);
      }
    }
  }

  // Maps.
  for (const MapRecord& m : source.maps) {
    ReportMap rm;
    rm.map_id = m.map_id;
    rm.created_frame_id = m.created_frame_id;
    rm.reason = m.reason;
    if (const MapEval* e = FindMapEval(eval, m.map_id)) {
      rm.aligned = e->gt_from_estimate.has_value();
      if (e->gt_from_estimate) rm.scale = e->gt_from_estimate->scale;
      if (e->ate) rm.ate_rmse_m = e->ate->rmse;
    }
    for (const MapMergeRecord& merge : source.merges) {
      if (merge.from_map_id != m.map_id) continue;
      rm.merged_into = merge.into_map_id;
      rm.merged_at_frame = merge.frame_id;
    }
    run.maps.push_back(rm);
  }
  std::sort(run.maps.begin(), run.maps.end(),
            [](const ReportMap& a, const ReportMap& b) { return a.map_id < b.map_id; });
  const auto find_map = [&run](map_t id) -> ReportMap* {
    for (ReportMap& m : run.maps) {
      if (m.map_id == id) return &m;
    }
    return nullptr;
  };
  for (const ReportFrame& f : run.frames) {
    if (!IsPosed(f.status)) continue;
    if (ReportMap* m = find_map(f.map_id)) {
      ++m->posed_frames;
      m->keyframes += f.is_keyframe;
    }
  }
  for (const MapPointRecord& p : source.points) {
    if (ReportMap* m = find_map(p.map_id)) m->points += !p.culled;
  }

  run.loss_stretches = FindLossStretches(run.frames, run.events);
  run.cloud = BuildReportPointCloud(source.points, eval, max_view_points);
  return run;
}

Eigen::Matrix3d PlotAxes(const std::vector<Eigen::Vector3d>& points) {
  if (points.size() < 2) return Eigen::Matrix3d::Identity();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  if (solver.info() != Eigen::Success) return Eigen::Matrix3d::Identity();
  Eigen::Matrix3d axes;
  for (int k = 0; k < 3; ++k) {
    // Eigen sorts the eigenvalues in increasing order.
    Eigen::Vector3d v = solver.eigenvectors().col(2 - k);
    Eigen::Index largest = 0;
    v.cwiseAbs().maxCoeff(&largest);
    if (v[largest] < 0) v = -v;
    axes.row(k) = v.transpose();
  }
  return axes;
}

}  // namespace slamdb
