// Trajectory accuracy and completeness of a SLAM run against ground truth.
//
// - Association: estimated and ground-truth poses are paired by timestamp
//   (eval/associate.h: nearest, one-to-one, |difference| <
//   max_time_difference).
// - ATE: each map (map_id) is aligned on its own: the Sim(3) (monocular
//   default) or SE(3) that best maps its estimated camera positions onto the
//   ground truth (geometry/align.h). A pose's error is the distance between
//   its aligned position and the ground-truth position. Maps with fewer than 3
//   matched poses, or degenerate ones (all positions equal or collinear), are
//   not aligned and contribute no errors. The combined figures pool the errors
//   of every aligned map's poses, each under its own map's alignment.
// - RPE (after TUM's evaluate_rpe with --fixed_delta, delta in seconds): for
//   every matched pose i of an aligned map, j is the matched pose of the same
//   map whose timestamp is closest to t_i + delta; the pair is kept when j > i
//   and |t_j - t_i - delta| <= max(half the map's median frame interval,
//   max_time_difference), so pairs never span a gap or run past the end. The
//   error of a pair is inv(est_i^-1 est_j) * (gt_i^-1 gt_j), the estimated
//   relative translation multiplied by the map's alignment scale; RPE reports
//   the RMSE of its translation norms (ground-truth units) and of its rotation
//   angles (degrees). Relative motion across maps is never compared.
// - Consistency (eval/scale_consistency.h): one alignment over every map's
//   matched poses (global ATE), the scale of each window of `window_poses`
//   matched poses, and the displacement error and short share of the
//   `stretch_seconds` stretches under the global alignment. These show scale
//   drift and split maps, which the per-map figures above hide.
// - TCR (Dou et al. 2024): online = tracked / input frames, overall =
//   (tracked + recovered) / input frames.
//
// All functions are pure and thread-compatible.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "eval/scale_consistency.h"
#include "geometry/align.h"
#include "geometry/rigid3.h"
#include "scene/types.h"

namespace slamdb {

// One estimated pose, from a database frame row or a TUM trajectory file.
struct EvalPose {
  double timestamp = 0;
  Rigid3d world_from_cam;
  map_t map_id = 0;
  FrameStatus status = FrameStatus::kTracked;
};

struct GroundTruthPose {
  double timestamp = 0;
  Rigid3d world_from_cam;
};

struct TrajectoryEvalOptions {
  AlignmentType alignment = AlignmentType::kSim3;
  // Largest timestamp difference of an associated pair, in seconds
  // (exclusive, as associate.py).
  double max_time_difference = 0.02;
  // Time between the two poses of an RPE pair, in seconds.
  double rpe_delta = 1.0;
  // Scale consistency: poses per window, and the stretch length in seconds.
  size_t window_poses = 100;
  double stretch_seconds = 1.0;

  bool Check() const;
};

struct ErrorStats {
  size_t count = 0;
  double rmse = 0;
  double mean = 0;
  double median = 0;  // Mean of the two middle values for an even count.
  double max = 0;
};

// Statistics of non-negative errors; nullopt when `errors` is empty.
std::optional<ErrorStats> ComputeErrorStats(std::vector<double> errors);

struct RpeStats {
  size_t pairs = 0;
  double trans_rmse = 0;    // Ground-truth units (metres).
  double rot_rmse_deg = 0;  // Degrees.
};

// An estimated pose associated with a ground-truth pose.
struct MatchedPose {
  size_t estimate_index = 0;      // Into the estimate passed in.
  size_t ground_truth_index = 0;  // Into the ground truth passed in.
  map_t map_id = 0;
  FrameStatus status = FrameStatus::kTracked;
  // Distance after the map's alignment; nullopt when the map is not aligned.
  std::optional<double> ate_error;
};

struct MapEval {
  map_t map_id = 0;
  size_t poses = 0;    // Estimated poses in this map.
  size_t matched = 0;  // Of those, associated with a ground-truth pose.
  // Maps this map's estimate onto the ground truth; nullopt: not aligned.
  std::optional<Sim3d> gt_from_estimate;
  std::optional<ErrorStats> ate;
  std::optional<RpeStats> rpe;  // nullopt: not aligned or no pair.
};

struct TrajectoryEval {
  size_t poses = 0;                  // Estimated poses.
  size_t matched = 0;                // Associated with a ground-truth pose.
  std::vector<MapEval> maps;         // By ascending map_id.
  std::vector<MatchedPose> matches;  // By ascending estimate timestamp.
  // Pooled over the aligned maps; nullopt when no map could be aligned.
  std::optional<ErrorStats> ate;
  // ATE over the poses with status kRecovered alone; nullopt when none.
  std::optional<ErrorStats> ate_recovered;
  // ... and over those with status kTracked alone (same alignment).
  std::optional<ErrorStats> ate_tracked;
  std::optional<RpeStats> rpe;
  // The alignment scale of the aligned map with the most matched poses
  // (lowest map_id on ties); nullopt when no map could be aligned.
  std::optional<double> scale;
  // Over every matched pose of every map, under one alignment.
  ScaleConsistency consistency;
};

// Precondition: options.Check().
TrajectoryEval EvaluateTrajectory(
    const std::vector<EvalPose>& estimate,
    const std::vector<GroundTruthPose>& ground_truth,
    const TrajectoryEvalOptions& options);

// Trajectory completeness of a run's input frames.
struct TcrStats {
  int64_t frames = 0;
  int64_t tracked = 0;
  int64_t recovered = 0;
  std::optional<double> online_tcr;   // nullopt when there are no frames.
  std::optional<double> overall_tcr;  // nullopt when there are no frames.
};

// `statuses` holds one entry per input frame.
TcrStats ComputeTcr(const std::vector<FrameStatus>& statuses);

}  // namespace slamdb
