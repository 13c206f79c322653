#include "eval/trajectory_eval.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "eval/associate.h"
#include "eval/median.h"
#include "util/check.h"

namespace slamdb {
namespace {

// Squared-error sums of RPE pairs, so per-map sums pool into one RMSE.
struct RpeSums {
  size_t pairs = 0;
  double trans_sq = 0;
  double rot_deg_sq = 0;

  void Add(const RpeSums& o) {
    pairs += o.pairs;
    trans_sq += o.trans_sq;
    rot_deg_sq += o.rot_deg_sq;
  }
  std::optional<RpeStats> Stats() const {
    if (pairs == 0) return std::nullopt;
    RpeStats s;
    s.pairs = pairs;
    s.trans_rmse = std::sqrt(trans_sq / pairs);
    s.rot_rmse_deg = std::sqrt(rot_deg_sq / pairs);
    return s;
  }
};

// RPE pairs of one aligned map; `matches` are its matched poses ordered by
// estimate timestamp.
RpeSums MapRpe(const std::vector<const MatchedPose*>& matches,
               const std::vector<EvalPose>& estimate,
               const std::vector<GroundTruthPose>& ground_truth, double scale,
               const TrajectoryEvalOptions& options) {
  RpeSums sums;
  std::vector<double> times;
  for (const MatchedPose* m : matches) {
    times.push_back(estimate[m->estimate_index].timestamp);
  }
  for (const auto& [i, j] :
       PairsAtDelta(times, options.rpe_delta, options.max_time_difference)) {
    const Rigid3d& est_i = estimate[matches[i]->estimate_index].world_from_cam;
    const Rigid3d& est_j = estimate[matches[j]->estimate_index].world_from_cam;
    const Rigid3d& gt_i =
        ground_truth[matches[i]->ground_truth_index].world_from_cam;
    const Rigid3d& gt_j =
        ground_truth[matches[j]->ground_truth_index].world_from_cam;
    Rigid3d est_rel = est_i.Inverse() * est_j;
    est_rel.translation *= scale;
    const Rigid3d gt_rel = gt_i.Inverse() * gt_j;
    const Rigid3d error = est_rel.Inverse() * gt_rel;
    const double rot_deg =
        RotationAngleDeg(Eigen::Quaterniond::Identity(), error.rotation);
    ++sums.pairs;
    sums.trans_sq += error.translation.squaredNorm();
    sums.rot_deg_sq += rot_deg * rot_deg;
  }
  return sums;
}

ScaleConsistencyOptions ConsistencyOptions(const TrajectoryEvalOptions& o) {
  ScaleConsistencyOptions c;
  c.alignment = o.alignment;
  c.window_poses = o.window_poses;
  c.stretch_seconds = o.stretch_seconds;
  c.max_time_difference = o.max_time_difference;
  return c;
}

}  // namespace

bool TrajectoryEvalOptions::Check() const {
  return std::isfinite(max_time_difference) && max_time_difference > 0 &&
         std::isfinite(rpe_delta) && rpe_delta > 0 &&
         ConsistencyOptions(*this).Check();
}

std::optional<ErrorStats> ComputeErrorStats(std::vector<double> errors) {
  if (errors.empty()) return std::nullopt;
  ErrorStats s;
  s.count = errors.size();
  double sum = 0;
  double sum_sq = 0;
  for (const double e : errors) {
    sum += e;
    sum_sq += e * e;
    s.max = std::max(s.max, e);
  }
  s.mean = sum / s.count;
  s.rmse = std::sqrt(sum_sq / s.count);
  s.median = Median(std::move(errors));
  return s;
}

TrajectoryEval EvaluateTrajectory(
    const std::vector<EvalPose>& estimate,
    const std::vector<GroundTruthPose>& ground_truth,
    const TrajectoryEvalOptions& options) {
  THROW_CHECK(options.Check());
  TrajectoryEval result;
  result.poses = estimate.size();

  std::vector<double> est_times, gt_times;
  for (const EvalPose& p : estimate) est_times.push_back(p.timestamp);
  for (const GroundTruthPose& p : ground_truth) gt_times.push_back(p.timestamp);
  for (const auto& [i, j] :
       AssociateTimestamps(est_times, gt_times, options.max_time_difference)) {
    MatchedPose m;
    m.estimate_index = i;
    m.ground_truth_index = j;
    m.map_id = estimate[i].map_id;
    m.status = estimate[i].status;
    result.matches.push_back(m);
  }
  result.matched = result.matches.size();

  // Group by map (std::map: ascending map_id), keeping timestamp order.
  std::map<map_t, MapEval> maps;
  std::map<map_t, std::vector<MatchedPose*>> map_matches;
  for (const EvalPose& p : estimate) {
    maps[p.map_id].map_id = p.map_id;
    ++maps[p.map_id].poses;
  }
  for (MatchedPose& m : result.matches) map_matches[m.map_id].push_back(&m);

  std::vector<double> all_errors, recovered_errors, tracked_errors;
  RpeSums all_rpe;
  const MapEval* largest_aligned = nullptr;
  for (auto& [map_id, map_eval] : maps) {
    const std::vector<MatchedPose*>& matches = map_matches[map_id];
    map_eval.matched = matches.size();
    std::vector<Eigen::Vector3d> est_positions, gt_positions;
    for (const MatchedPose* m : matches) {
      est_positions.push_back(
          estimate[m->estimate_index].world_from_cam.translation);
      gt_positions.push_back(
          ground_truth[m->ground_truth_index].world_from_cam.translation);
    }
    map_eval.gt_from_estimate =
        AlignPointSets(est_positions, gt_positions, options.alignment);
    if (!map_eval.gt_from_estimate) continue;
    const Sim3d& gt_from_est = *map_eval.gt_from_estimate;

    std::vector<double> errors;
    for (size_t k = 0; k < matches.size(); ++k) {
      const double e =
          (gt_from_est * est_positions[k] - gt_positions[k]).norm();
      matches[k]->ate_error = e;
      errors.push_back(e);
      if (matches[k]->status == FrameStatus::kRecovered)
        recovered_errors.push_back(e);
      if (matches[k]->status == FrameStatus::kTracked)
        tracked_errors.push_back(e);
    }
    all_errors.insert(all_errors.end(), errors.begin(), errors.end());
    map_eval.ate = ComputeErrorStats(std::move(errors));

    const std::vector<const MatchedPose*> const_matches(matches.begin(),
                                                        matches.end());
    const RpeSums rpe = MapRpe(const_matches, estimate, ground_truth,
                               gt_from_est.scale, options);
    map_eval.rpe = rpe.Stats();
    all_rpe.Add(rpe);

    if (largest_aligned == nullptr ||
        map_eval.matched > largest_aligned->matched) {
      largest_aligned = &map_eval;
    }
  }

  result.ate = ComputeErrorStats(std::move(all_errors));
  result.ate_recovered = ComputeErrorStats(std::move(recovered_errors));
  result.ate_tracked = ComputeErrorStats(std::move(tracked_errors));
  result.rpe = all_rpe.Stats();
  if (largest_aligned != nullptr)
    result.scale = largest_aligned->gt_from_estimate->scale;
  for (auto& [map_id, map_eval] : maps)
    result.maps.push_back(std::move(map_eval));

  std::vector<PositionPair> pairs;
  for (const MatchedPose& m : result.matches) {
    PositionPair p;
    p.timestamp = estimate[m.estimate_index].timestamp;
    p.estimate = estimate[m.estimate_index].world_from_cam.translation;
    p.ground_truth = ground_truth[m.ground_truth_index].world_from_cam.translation;
    pairs.push_back(p);
  }
  result.consistency =
      EvaluateScaleConsistency(std::move(pairs), ConsistencyOptions(options));
  return result;
}

TcrStats ComputeTcr(const std::vector<FrameStatus>& statuses) {
  TcrStats s;
  s.frames = static_cast<int64_t>(statuses.size());
  for (const FrameStatus status : statuses) {
    if (status == FrameStatus::kTracked) ++s.tracked;
    if (status == FrameStatus::kRecovered) ++s.recovered;
  }
  if (s.frames > 0) {
    s.online_tcr = static_cast<double>(s.tracked) / s.frames;
    s.overall_tcr = static_cast<double>(s.tracked + s.recovered) / s.frames;
  }
  return s;
}

}  // namespace slamdb
