// Nonlinear refinement: motion-only pose optimization (ORB-SLAM's
// Optimizer::PoseOptimization, a hand-written Levenberg-Marquardt on the
// 6-DoF pose) and local bundle adjustment over keyframe poses and map points
// (Ceres).
//
// All observations are undistorted pixels under the pinhole K and carry the
// pyramid octave of their keypoint: the error of an observation is weighted by
// its information 1 / sigma^2 with sigma = scale_factor^octave, and the
// outlier tests compare that weighted squared error (chi2, 2 DOF) to
// chi2_threshold (5.991, the 95% quantile).
//
// Pure functions: no threads of their own (Ceres runs single-threaded), no
// state; the same input gives bit-identical output, whatever the iteration
// order of the input hash maps (the order of the observations is part of the
// input).
#pragma once

#include <atomic>

#include <cmath>
#include <cstddef>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include <Eigen/Core>

#include "geometry/rigid3.h"
#include "scene/types.h"

namespace slamdb {

// Pixel projection of `point3d` (world) under `cam_from_world` and K.
// `*depth` receives the camera-frame depth; the pixel is meaningless when it
// is <= 0.
Eigen::Vector2d ProjectToPixel(const Eigen::Matrix3d& K,
                               const Rigid3d& cam_from_world,
                               const Eigen::Vector3d& point3d, double* depth);

// Information-weighted squared reprojection error (chi2) of one observation,
// or +infinity when the point is not in front of the camera.
double ReprojectionChi2(const Eigen::Matrix3d& K, const Rigid3d& cam_from_world,
                        const Eigen::Vector3d& point3d,
                        const Eigen::Vector2d& observed_uv, int octave,
                        double scale_factor);

// 1 / scale_factor^(2 * octave): ORB-SLAM's invLevelSigma2.
inline double OctaveInformation(int octave, double scale_factor) {
  return std::pow(scale_factor, -2.0 * octave);
}

////////////////////////////////////////////////////////////////////////////////
// Motion-only BA.
////////////////////////////////////////////////////////////////////////////////

// One 2D-3D correspondence of a frame with a fixed world point.
struct PoseObservation {
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();       // Undistorted pixels.
  Eigen::Vector3d point3d = Eigen::Vector3d::Zero();  // World frame.
  int octave = 0;
};

struct PoseOptimizationOptions {
  // ORB pyramid scale factor; sigma of an observation = scale_factor^octave.
  double scale_factor = 1.2;
  // Outlier test on the information-weighted squared error (2 DOF, 95%).
  double chi2_threshold = 5.991;
  // Huber loss threshold on the weighted error norm (ORB-SLAM: sqrt(5.991)).
  double huber_delta = std::sqrt(5.991);
  // Rounds of optimization; after each one every observation is classified
  // again (outliers leave the next round, inliers are re-admitted).
  int num_rounds = 4;
  // Levenberg-Marquardt iterations per round.
  int iterations_per_round = 10;
  // The first num_robust_rounds rounds use the Huber loss, the remaining ones
  // plain least squares on the inliers (ORB-SLAM drops the kernel after its
  // third round). Set to num_rounds to keep the Huber loss throughout.
  int num_robust_rounds = 3;
  // Fewer inliers than this before a round: the optimization stops and fails.
  int min_inliers = 3;

  bool Check() const;
};

enum class PoseOptimizationFailure {
  kNone,
  kTooFewObservations,  // The input had fewer than min_inliers observations.
  kTooFewInliers,       // A round ended with fewer than min_inliers inliers.
  kSolverFailed,        // The cost at the start of a round is not finite.
};

const char* ToString(PoseOptimizationFailure reason);

struct PoseOptimizationResult {
  bool success = false;
  PoseOptimizationFailure reason = PoseOptimizationFailure::kNone;
  // The refined pose; on failure the last pose reached (or the initial one).
  Rigid3d cam_from_world;
  // One flag per input observation (1 = inlier) after the last round.
  std::vector<char> inlier_mask;
  int num_inliers = 0;
};

// ORB-SLAM's Optimizer::PoseOptimization: refines `initial_cam_from_world`
// against fixed world points. Every observation starts as an inlier; each
// round optimizes over the current inliers and then reclassifies all
// observations (chi2 > chi2_threshold or behind the camera = outlier).
// Success requires at least min_inliers inliers at the end; judging whether
// that is enough to call a frame tracked is the caller's business.
//
// Each round runs at most iterations_per_round Levenberg-Marquardt steps
// (rejected ones count) on the left perturbation
// cam_from_world <- (Exp(omega), v) * cam_from_world with the analytic
// pinhole Jacobian, Huber rounds as IRLS; it stops early once the step is
// negligible (1e-10 relative), and rejects steps that put a point behind the
// camera. It reaches the same per-round minimum as the former Ceres
// implementation (kept as the baseline in pose_optimization_bench.cc), more
// tightly, 11-16x faster there (about 0.4 ms for 1000 observations).
// Throws CheckError if !options.Check().
PoseOptimizationResult OptimizePoseMotionOnly(
    const std::vector<PoseObservation>& observations, const Eigen::Matrix3d& K,
    const Rigid3d& initial_cam_from_world,
    const PoseOptimizationOptions& options = PoseOptimizationOptions());

////////////////////////////////////////////////////////////////////////////////
// Bundle adjustment.
////////////////////////////////////////////////////////////////////////////////

// One observation of map point `point_id` in the image of pose `pose_id`.
struct BundleAdjustmentObservation {
  frame_t pose_id = kInvalidFrameId;
  point3d_t point_id = kInvalidPoint3dId;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  // Undistorted pixels.
  int octave = 0;
};

// The input of BundleAdjust: plain values keyed by id.
struct BundleAdjustmentProblem {
  // cam_from_world of every keyframe that has observations.
  std::unordered_map<frame_t, Rigid3d> poses;
  // Poses held constant (ORB-SLAM's local BA: keyframes that see local points
  // without being local). At least one observed pose (or three observed
  // points) must be fixed to hold the gauge.
  std::unordered_set<frame_t> fixed_pose_ids;
  // World positions of the map points.
  std::unordered_map<point3d_t, Eigen::Vector3d> points;
  // Points held constant (e.g. a map being extended by a recovered frame).
  std::unordered_set<point3d_t> fixed_point_ids;
  std::vector<BundleAdjustmentObservation> observations;
};

// Free poses up to which bundle adjustment uses the dense Schur solver
// (BundleAdjust, RefineIntrinsics).
constexpr int kMaxFreePosesForDenseSchur = 30;

struct BundleAdjustmentOptions {
  double scale_factor = 1.2;
  double chi2_threshold = 5.991;
  double huber_delta = std::sqrt(5.991);
  // Levenberg-Marquardt iterations (ORB-SLAM3's local BA: 10).
  int max_iterations = 10;
  // ORB-SLAM2's local BA: after the first pass, drop the observations that
  // fail the chi2 test and optimize again without the robust loss for
  // second_pass_iterations iterations.
  bool second_pass_without_outliers = false;
  int second_pass_iterations = 10;
  // Linear solver: DENSE_SCHUR up to this many free poses, SPARSE_SCHUR above
  // it (SetSchurLinearSolver).
  int max_free_poses_for_dense = kMaxFreePosesForDenseSchur;
  // Ceres convergence tolerances.
  double function_tolerance = 1e-6;
  double gradient_tolerance = 1e-10;
  double parameter_tolerance = 1e-8;
  // ORB-SLAM's pbStopFlag: when set and it becomes true (from another
  // thread), the solver stops after the current iteration, keeps what it
  // reached and skips the second pass. Null: never stops early.
  const std::atomic<bool>* stop = nullptr;

  bool Check() const;
};

enum class BundleAdjustmentFailure {
  kNone,
  kNothingToOptimize,  // No observation touches a free pose or point.
  kSolverFailed,       // Ceres reported a failure (e.g. non-finite cost).
};

const char* ToString(BundleAdjustmentFailure reason);

struct BundleAdjustmentResult {
  bool success = false;
  BundleAdjustmentFailure reason = BundleAdjustmentFailure::kNone;
  // Every input pose and point; free ones updated, fixed and unobserved ones
  // as given. On failure these are the input values.
  std::unordered_map<frame_t, Rigid3d> poses;
  std::unordered_map<point3d_t, Eigen::Vector3d> points;
  // Indices into problem.observations failing the final test (chi2 >
  // chi2_threshold or behind the camera), ascending: the caller erases them.
  std::vector<size_t> outlier_observations;
  // Ceres cost (0.5 * sum of robustified squared weighted residuals).
  double initial_cost = 0;
  double final_cost = 0;
  int num_iterations = 0;
  // Ceres' name of the linear solver of the (last) pass, e.g. "DENSE_SCHUR".
  std::string linear_solver_used;
  // options.stop ended the optimization early.
  bool stopped = false;
};

// Local bundle adjustment: jointly refines the free poses and points of
// `problem` by minimizing the Huber-robustified information-weighted
// reprojection error, then classifies every observation.
//
// Gauge: with a single fixed pose (two-view initialization, a monocular map
// seeded by one keyframe) the scale stays free; Levenberg-Marquardt damping
// keeps it near its initial value but does not hold it. The two-view
// initializer therefore fixes the first pose, runs BundleAdjust, and then
// rescales the map itself so that the median scene depth in the first view is
// 1 (ORB-SLAM's CreateInitialMapMonocular).
//
// An observation whose point starts behind (or on) its camera is left out of
// the optimization and reported as an outlier.
//
// Preconditions (CheckError otherwise): options.Check(); every observation
// refers to a pose and a point in the problem; at least one observed pose,
// or at least three observed points, are fixed.
BundleAdjustmentResult BundleAdjust(
    const BundleAdjustmentProblem& problem, const Eigen::Matrix3d& K,
    const BundleAdjustmentOptions& options = BundleAdjustmentOptions());

}  // namespace slamdb
