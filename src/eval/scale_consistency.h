// Scale consistency of a monocular trajectory: figures that a per-map ATE
// can hide. A trajectory whose scale shrinks 5x halfway keeps a small ATE
// when the camera stays in a small volume; these figures do not.
//
// - Global alignment: one Sim(3) (or SE(3)) over every matched pose of every
//   map; `ate` is the error of all posed frames under it (split maps with
//   different scales or frames show here, not in the per-map ATE).
// - Window scales: the matched poses, in timestamp order across maps, are
//   cut into windows of `window_poses` consecutive poses (a remainder of
//   fewer than half a window joins the last window); each window gets its own
//   Sim(3) fit, and its scale is reported. `scale_ratio` is the largest
//   window scale over the smallest: 1 for a trajectory without scale drift.
//   Degenerate windows (camera still, or moving on a line) get no scale.
// - Stretches: every matched pose i is paired with the matched pose j whose
//   timestamp is closest to t_i + stretch_seconds (j > i, within half the
//   median frame interval or max_time_difference of it, as RPE). The
//   displacement error of a stretch is |s R (p_j - p_i) - (g_j - g_i)| under
//   the global alignment; `displacement_rmse` is their RMSE (ground-truth
//   units). A stretch is short when its aligned estimated displacement is
//   under `short_ratio` of the true one; only stretches whose true
//   displacement is at least `min_true_share` of the median true
//   displacement are counted (a camera standing still has no ratio).
//
// Pure functions, thread-compatible.
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include "geometry/align.h"
#include "geometry/rigid3.h"

namespace slamdb {

struct ScaleConsistencyOptions {
  AlignmentType alignment = AlignmentType::kSim3;
  size_t window_poses = 100;
  double stretch_seconds = 1.0;
  double short_ratio = 0.5;
  double min_true_share = 0.1;
  // Tolerance of a stretch's end (seconds), as TrajectoryEvalOptions.
  double max_time_difference = 0.02;

  bool Check() const;
};

// One matched pose: estimated and ground-truth camera positions.
struct PositionPair {
  double timestamp = 0;
  Eigen::Vector3d estimate = Eigen::Vector3d::Zero();
  Eigen::Vector3d ground_truth = Eigen::Vector3d::Zero();
};

struct WindowScale {
  size_t first = 0;  // Index of the window's first pose (timestamp order).
  size_t poses = 0;
  double start_time = 0;
  double end_time = 0;
  std::optional<double> scale;  // nullopt: degenerate window.
};

struct ScaleConsistency {
  // Maps every estimated position onto the ground truth; nullopt when the
  // matched poses are degenerate (then nothing below is computed).
  std::optional<Sim3d> gt_from_estimate;
  std::optional<double> ate_rmse;  // Under gt_from_estimate.
  std::vector<WindowScale> windows;
  std::optional<double> min_window_scale;
  std::optional<double> max_window_scale;
  std::optional<double> scale_ratio;  // max / min; nullopt below 2 windows.
  size_t stretches = 0;
  std::optional<double> displacement_rmse;
  size_t counted_stretches = 0;  // Those with enough true displacement.
  size_t short_stretches = 0;
  std::optional<double> short_stretch_share;
};

// `pairs` in any order (sorted by timestamp here). Precondition:
// options.Check().
ScaleConsistency EvaluateScaleConsistency(std::vector<PositionPair> pairs,
                                          const ScaleConsistencyOptions& options);

}  // namespace slamdb
