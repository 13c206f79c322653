#include "mapping/local_ba.h"

#include <algorithm>
#include <unordered_set>

#include "util/check.h"

namespace slamdb {

bool LocalBundleAdjustmentOptions::Check() const {
  return ba.Check() && max_local_keyframes >= 0 && min_fixed_keyframes >= 0;
}

LocalWindow GatherLocalWindow(const Map& map, frame_t keyframe_id,
                              const MappingContext& context,
                              int max_local_keyframes) {
  LocalWindow w;
  w.local_keyframes.push_back(keyframe_id);
  if (max_local_keyframes != 1) {
    const int max_neighbors =
        max_local_keyframes > 1 ? max_local_keyframes - 1 : 0;
    for (frame_t id :
         CovisibleKeyframes(map, keyframe_id, max_neighbors, context)) {
      w.local_keyframes.push_back(id);
    }
  }
  const std::unordered_set<frame_t> local(w.local_keyframes.begin(),
                                          w.local_keyframes.end());
  std::unordered_set<point3d_t> seen_points;
  for (frame_t id : w.local_keyframes) {
    for (point3d_t pid : map.keyframe(id).point_ids) {
      if (pid != kInvalidPoint3dId && seen_points.insert(pid).second) {
        w.points.push_back(pid);
      }
    }
  }
  std::unordered_set<frame_t> seen_fixed;
  for (point3d_t pid : w.points) {
    for (const auto& [frame_id, kp] : map.point(pid).observations) {
      if (!local.count(frame_id) && seen_fixed.insert(frame_id).second) {
        w.fixed_keyframes.push_back(frame_id);
      }
    }
  }
  return w;
}

BundleAdjustmentProblem BuildLocalProblem(const Map& map,
                                          const LocalWindow& window,
                                          frame_t gauge_keyframe) {
  BundleAdjustmentProblem problem;
  for (frame_t id : window.local_keyframes) {
    problem.poses[id] = map.keyframe(id).cam_from_world;
    if (id == gauge_keyframe) problem.fixed_pose_ids.insert(id);
  }
  for (frame_t id : window.fixed_keyframes) {
    problem.poses[id] = map.keyframe(id).cam_from_world;
    problem.fixed_pose_ids.insert(id);
  }
  for (point3d_t pid : window.points) {
    const MapPoint& p = map.point(pid);
    problem.points[pid] = p.position;
    for (const auto& [frame_id, kp_idx] : p.observations) {
      const Keypoint& kp = map.keyframe(frame_id).keypoints()[kp_idx];
      BundleAdjustmentObservation o;
      o.pose_id = frame_id;
      o.point_id = pid;
      o.uv = Eigen::Vector2d(kp.u, kp.v);
      o.octave = kp.octave;
      problem.observations.push_back(o);
    }
  }
  return problem;
}

LocalWindow WholeMapWindow(const Map& map) {
  LocalWindow w;
  w.local_keyframes = map.KeyframeIds();
  for (const auto& [pid, point] : map.points()) {
    if (!point.observations.empty()) w.points.push_back(pid);
  }
  std::sort(w.points.begin(), w.points.end());
  return w;
}

void FixOldestLocalKeyframes(frame_t gauge_keyframe, int min_fixed, LocalWindow* window) {
  std::vector<frame_t>& local = window->local_keyframes;
  int fixed = static_cast<int>(window->fixed_keyframes.size());
  if (std::find(local.begin(), local.end(), gauge_keyframe) != local.end()) ++fixed;
  // Nothing fixed: nothing anchors the window at all, and it is skipped.
  while (fixed > 0 && fixed < min_fixed && local.size() > 1) {
    auto oldest = local.end();
    for (auto it = local.begin() + 1; it != local.end(); ++it) {
      if (*it != gauge_keyframe && (oldest == local.end() || *it < *oldest)) oldest = it;
    }
    if (oldest == local.end()) return;
    window->fixed_keyframes.push_back(*oldest);
    local.erase(oldest);
    ++fixed;
  }
}

LocalBundleAdjustmentSummary LocalBundleAdjust(
    frame_t keyframe_id, frame_t gauge_keyframe, const MappingContext& context,
    const LocalBundleAdjustmentOptions& options,
    int min_observations_after_erase, MapEditor* editor) {
  THROW_CHECK(options.Check());
  LocalWindow window = GatherLocalWindow(editor->map(), keyframe_id, context,
                                         options.max_local_keyframes);
  FixOldestLocalKeyframes(gauge_keyframe, options.min_fixed_keyframes, &window);
  return AdjustWindow(window, gauge_keyframe, context, options.ba,
                      min_observations_after_erase, editor);
}

LocalBundleAdjustmentSummary GlobalBundleAdjust(frame_t gauge_keyframe,
                                                const MappingContext& context,
                                                const BundleAdjustmentOptions& options,
                                                int min_observations_after_erase,
                                                MapEditor* editor) {
  THROW_CHECK(editor->map().HasKeyframe(gauge_keyframe));
  return AdjustWindow(WholeMapWindow(editor->map()), gauge_keyframe, context, options,
                      min_observations_after_erase, editor);
}

LocalBundleAdjustmentSummary SummarizeProblem(const BundleAdjustmentProblem& problem) {
  LocalBundleAdjustmentSummary s;
  s.num_fixed_keyframes = static_cast<int>(problem.fixed_pose_ids.size());
  s.num_free_keyframes = static_cast<int>(problem.poses.size()) - s.num_fixed_keyframes;
  s.num_points = static_cast<int>(problem.points.size());
  s.num_observations = static_cast<int>(problem.observations.size());
  return s;
}

LocalBundleAdjustmentSummary AdjustWindow(const LocalWindow& window, frame_t gauge_keyframe,
                                          const MappingContext& context,
                                          const BundleAdjustmentOptions& options,
                                          int min_observations_after_erase,
                                          MapEditor* editor) {
  THROW_CHECK(options.Check());
  const Map& map = editor->map();
  const BundleAdjustmentProblem problem =
      BuildLocalProblem(map, window, gauge_keyframe);
  LocalBundleAdjustmentSummary s = SummarizeProblem(problem);
  if (problem.fixed_pose_ids.empty()) {
    s.skipped_reason = "no fixed keyframe";
    return s;
  }
  if (problem.observations.empty()) {
    s.skipped_reason = "no observations";
    return s;
  }

  BundleAdjustmentOptions ba = options;
  ba.scale_factor = context.scale_factor;
  const BundleAdjustmentResult result = BundleAdjust(problem, context.K, ba);
  s.initial_cost = result.initial_cost;
  s.final_cost = result.final_cost;
  s.stopped = result.stopped;
  if (!result.success) {
    s.skipped_reason = ToString(result.reason);
    return s;
  }
  s.ran = true;

  for (frame_t id : window.local_keyframes) {
    if (!problem.fixed_pose_ids.count(id)) {
      editor->SetKeyframePose(id, result.poses.at(id));
    }
  }
  for (point3d_t pid : window.points) {
    editor->SetPointPosition(pid, result.points.at(pid));
  }
  for (size_t k : result.outlier_observations) {
    const BundleAdjustmentObservation& o = problem.observations[k];
    if (!map.HasPoint(o.point_id)) continue;  // Culled by an earlier outlier.
    ++s.num_outliers;
    if (editor->EraseObservation(o.point_id, o.pose_id,
                                 min_observations_after_erase)) {
      ++s.num_culled_points;
    }
  }
  for (point3d_t pid : window.points) {
    if (map.HasPoint(pid)) editor->UpdateNormalAndDepth(pid);
  }
  return s;
}

}  // namespace slamdb
