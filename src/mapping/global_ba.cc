#include "mapping/global_ba.h"

#include <algorithm>
#include <exception>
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
// since, in id order, each following its most covisible keyframe that has
// one. Keyframes that find none keep their pose (not listed).
std::map<frame_t, Rigid3d> NewKeyframePoses(const Map& map,
                                            const BundleAdjustmentResult& result,
                                            const MappingContext& context) {
  std::map<frame_t, Rigid3d> after;
  for (const auto& [id, pose] : result.poses) {
    if (map.HasKeyframe(id)) after[id] = pose;
  }
  for (frame_t id : map.KeyframeIds()) {
    if (after.count(id)) continue;
    for (frame_t parent : CovisibleKeyframes(map, id, 0, context)) {
      auto it = after.find(parent);
      if (it == after.end()) continue;
      const Rigid3d from_parent =
          map.keyframe(id).cam_from_world * map.keyframe(parent).cam_from_world.Inverse();
      after[id] = from_parent * it->second;
      break;
    }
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

}  // namespace

LocalBundleAdjustmentSummary ApplyGlobalBa(const GlobalBaOutcome& outcome,
                                           const MappingContext& context,
                                           int min_observations_after_erase,
                                           MapEditor* editor) {
  const BundleAdjustmentProblem& problem = outcome.job.problem;
  const BundleAdjustmentResult& result = outcome.result;
  THROW_CHECK_EQ(editor->map().id(), outcome.job.map_id);
  LocalBundleAdjustmentSummary s;
  s.num_fixed_keyframes = static_cast<int>(problem.fixed_pose_ids.size());
  s.num_free_keyframes = static_cast<int>(problem.poses.size()) - s.num_fixed_keyframes;
  s.num_points = static_cast<int>(problem.points.size());
  s.num_observations = static_cast<int>(problem.observations.size());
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
    if (!map.HasPoint(o.point_id) || !map.point(o.point_id).observations.count(o.pose_id)) {
      continue;  // Erased or culled since.
    }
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

GlobalBaWorker::GlobalBaWorker(const MappingContext& context, BundleAdjustmentOptions options)
    : K_(context.K), options_(std::move(options)) {
  options_.scale_factor = context.scale_factor;
  options_.stop = &stop_;
  THROW_CHECK(options_.Check());
}

GlobalBaWorker::~GlobalBaWorker() { Cancel(); }

void GlobalBaWorker::Join() {
  if (thread_.joinable()) thread_.join();
}

void GlobalBaWorker::Cancel() {
  stop_.store(true, std::memory_order_relaxed);
  Join();
  stop_.store(false, std::memory_order_relaxed);
  MutexLock lock(&mutex_);
  done_ = false;
  outcome_.reset();
  error_ = nullptr;
}

void GlobalBaWorker::Start(GlobalBaJob job) {
  Cancel();
  thread_ = std::thread([this, job = std::move(job)]() mutable {
    const Timer timer;
    GlobalBaOutcome outcome;
    std::exception_ptr error;
    try {
      outcome.result = BundleAdjust(job.problem, K_, options_);
    } catch (...) {
      error = std::current_exception();
    }
    outcome.ms = timer.ElapsedMs();
    outcome.job = std::move(job);
    MutexLock lock(&mutex_);
    outcome_ = std::move(outcome);
    error_ = error;
    done_ = true;
  });
}

std::optional<GlobalBaOutcome> GlobalBaWorker::Take(bool wait) {
  if (!thread_.joinable()) return std::nullopt;
  if (!wait) {
    MutexLock lock(&mutex_);
    if (!done_) return std::nullopt;
  }
  Join();
  MutexLock lock(&mutex_);
  std::optional<GlobalBaOutcome> outcome = std::move(outcome_);
  outcome_.reset();
  done_ = false;
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
  return outcome;
}

}  // namespace slamdb
