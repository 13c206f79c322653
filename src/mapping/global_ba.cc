#include "mapping/global_ba.h"

#include <algorithm>
#include <map>
#include <utility>

#include "util/check.h"
#include "util/timer.h"

namespace slamdb {

GlobalBaJob MakeGlobalBaJob(const Map& map, frame_t gauge_keyframe) {
  THROW_CHECK(map.HasKeyframe(gauge_keyframe));
  GlobalBaJob job;
  job.map_id = map.id();
  job.problem = BuildLocalProblem(map, WholeMapWindow(map), gauge_keyframe);
  return job;
}

namespace {

// The new pose of every keyframe of the map: the job's, then those made
// since, round by round, each following its most covisible keyframe posed
// in an earlier round. Keyframes that find none keep their pose (not
// listed).
std::map<frame_t, Rigid3d> NewKeyframePoses(const Map& map,
                                            const BundleAdjustmentResult& result,
                                            const MappingContext& context) {
  std::map<frame_t, Rigid3d> after;
  for (const auto& [id, pose] : result.poses) {
    if (map.HasKeyframe(id)) after[id] = pose;
  }
  std::vector<frame_t> waiting;
  for (frame_t id : map.KeyframeIds()) {
    if (!after.count(id)) waiting.push_back(id);
  }
  // Round by round: a keyframe follows only parents posed in earlier rounds,
  // so the result does not depend on the order of the ids.
  while (!waiting.empty()) {
    std::map<frame_t, Rigid3d> followed;
    std::vector<frame_t> still_waiting;
    for (frame_t id : waiting) {
      for (frame_t parent : CovisibleKeyframes(map, id, 0, context)) {
        auto it = after.find(parent);
        if (it == after.end()) continue;
        const Rigid3d from_parent =
            map.keyframe(id).cam_from_world * map.keyframe(parent).cam_from_world.Inverse();
        followed[id] = from_parent * it->second;
        break;
      }
      if (!followed.count(id)) still_waiting.push_back(id);
    }
    if (followed.empty()) break;
    after.insert(followed.begin(), followed.end());
    waiting = std::move(still_waiting);
  }
  return after;
}

// The keyframe a point made since the job follows: its first keyframe if
// that has a new pose, else its first observer that has one.
frame_t PointParent(const MapPoint& point, const std::map<frame_t, Rigid3d>& after) {
  if (after.count(point.first_keyframe)) return point.first_keyframe;
  for (const auto& [frame_id, kp] : point.observations) {
    if (after.count(frame_id)) return frame_id;
  }
  return kInvalidFrameId;
}

// Whether the map still holds observation `o` of the problem: the point,
// seen by the keyframe in the keypoint at o.uv.
bool ObservesAt(const Map& map, const BundleAdjustmentObservation& o) {
  if (!map.HasPoint(o.point_id) || !map.HasKeyframe(o.pose_id)) return false;
  const auto& observations = map.point(o.point_id).observations;
  auto it = observations.find(o.pose_id);
  if (it == observations.end()) return false;
  const Keypoint& kp = map.keyframe(o.pose_id).keypoints()[it->second];
  return kp.u == o.uv.x() && kp.v == o.uv.y();
}

}  // namespace

LocalBundleAdjustmentSummary ApplyGlobalBa(const GlobalBaOutcome& outcome,
                                           const MappingContext& context,
                                           int min_observations_after_erase,
                                           MapEditor* editor) {
  const BundleAdjustmentProblem& problem = outcome.job.problem;
  const BundleAdjustmentResult& result = outcome.result;
  THROW_CHECK_EQ(editor->map().id(), outcome.job.map_id);
  LocalBundleAdjustmentSummary s = SummarizeProblem(problem);
  s.initial_cost = result.initial_cost;
  s.final_cost = result.final_cost;
  s.stopped = result.stopped;
  if (!result.success) {
    s.skipped_reason = ToString(result.reason);
    return s;
  }
  if (result.stopped) {
    s.skipped_reason = "stopped";
    return s;
  }
  s.ran = true;
  const Map& map = editor->map();
  const std::map<frame_t, Rigid3d> after = NewKeyframePoses(map, result, context);

  // Points first: those made since need their parent's pose before it moves.
  std::vector<point3d_t> point_ids;
  for (const auto& [pid, point] : map.points()) point_ids.push_back(pid);
  std::sort(point_ids.begin(), point_ids.end());
  for (point3d_t pid : point_ids) {
    auto adjusted = result.points.find(pid);
    if (adjusted != result.points.end()) {
      editor->SetPointPosition(pid, adjusted->second);
      continue;
    }
    const MapPoint& point = map.point(pid);
    const frame_t parent = PointParent(point, after);
    if (parent == kInvalidFrameId) continue;
    const Eigen::Vector3d in_parent = map.keyframe(parent).cam_from_world * point.position;
    editor->SetPointPosition(pid, after.at(parent).Inverse() * in_parent);
  }
  for (const auto& [id, pose] : after) {
    if (!problem.fixed_pose_ids.count(id)) editor->SetKeyframePose(id, pose);
  }
  for (size_t k : result.outlier_observations) {
    const BundleAdjustmentObservation& o = problem.observations[k];
    if (!ObservesAt(map, o)) continue;  // Erased, culled or moved since.
    ++s.num_outliers;
    if (editor->EraseObservation(o.point_id, o.pose_id, min_observations_after_erase)) {
      ++s.num_culled_points;
    }
  }
  for (point3d_t pid : point_ids) {
    if (map.HasPoint(pid)) editor->UpdateNormalAndDepth(pid);
  }
  return s;
}

GlobalBaOutcome RunGlobalBaJob(GlobalBaJob job, const MappingContext& context,
                               BundleAdjustmentOptions options, const std::atomic<bool>& stop) {
  options.scale_factor = context.scale_factor;
  options.stop = &stop;
  const Timer timer;
  GlobalBaOutcome outcome;
  outcome.result = BundleAdjust(job.problem, context.K, options);
  outcome.ms = timer.ElapsedMs();
  outcome.job = std::move(job);
  return outcome;
}

}  // namespace slamdb
