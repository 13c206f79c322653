// Absolute pose from 2D-3D correspondences: P3P (OpenCV's AP3P) inside the
// deterministic RANSAC of estimators/ransac.h with MSAC scoring, then a
// nonlinear refinement on the inliers (OptimizePoseMotionOnly).
//
// Used by relocalization and by the recovery worker, which re-registers lost
// frames against the map. Pure function, no threads; the same input and
// options (including random_seed) give bit-identical results.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "geometry/rigid3.h"

namespace slamdb {

struct PnpOptions {
  // A correspondence is an inlier when it lies in front of the camera and
  // reprojects within this many (undistorted) pixels.
  double max_reprojection_error_px = 4.0;
  // Fewer inliers than this: failure (ORB-SLAM relocalization asks for 10
  // RANSAC inliers, then 50 after optimization; the caller decides the rest).
  int min_inliers = 15;
  // RANSAC stops after max_iterations samples, or earlier once the best
  // hypothesis' inlier ratio gives `confidence` of having drawn an all-inlier
  // sample, but never before min_iterations samples. confidence 1 always
  // draws max_iterations samples.
  int min_iterations = 0;
  int max_iterations = 1000;
  double confidence = 0.9999;
  // Seed of the sampler; fixed so that results are reproducible.
  uint64_t random_seed = 42;
  // Refine the best hypothesis by nonlinear least squares on its inliers
  // (Huber loss at the inlier threshold), then re-classify all
  // correspondences; two passes. A refined pose is kept only if its MSAC
  // score is at least the hypothesis' one.
  bool refine = true;
  int refine_iterations = 20;

  bool Check() const;
};

enum class PnpFailure {
  kNone,
  kTooFewCorrespondences,  // Fewer correspondences than max(4, min_inliers).
  // No sample gave a P3P solution explaining at least three correspondences
  // (degenerate data, e.g. collinear points), and no usable prior.
  kNoHypothesis,
  kTooFewInliers,  // The best hypothesis has fewer than min_inliers.
};

const char* ToString(PnpFailure reason);

struct PnpResult {
  bool success = false;
  PnpFailure reason = PnpFailure::kNone;
  // The estimated pose; identity on failure.
  Rigid3d cam_from_world;
  // One flag per correspondence (1 = inlier); all zero on failure.
  std::vector<char> inlier_mask;
  // Inliers of cam_from_world; 0 on failure.
  int num_inliers = 0;
  // Diagnostics, also filled on failure: the inlier count of the best
  // hypothesis (before refinement), the RANSAC samples drawn, and whether the
  // best hypothesis was the prior pose.
  int best_hypothesis_inliers = 0;
  int num_iterations = 0;
  bool prior_was_best = false;
};

// Estimates cam_from_world with points2d[i] ~ project(K, cam_from_world *
// points3d[i]), points2d in undistorted pixels under the pinhole
// K = [fx 0 cx; 0 fy cy; 0 0 1] and points3d in world coordinates.
//
// `prior_cam_from_world` (e.g. the rough pose of a frame from tracking) is one
// more hypothesis, scored like the sampled ones after sampling: when it
// explains the data better than the RANSAC winner it replaces it (and is
// refined), so a good prior rescues a frame whose samples all failed; a wrong
// one costs one scoring pass. It does not shorten the sampling.
//
// Preconditions (CheckError otherwise): points2d.size() == points3d.size(),
// options.Check(), fx, fy > 0.
PnpResult EstimatePosePnpRansac(
    const std::vector<Eigen::Vector2d>& points2d,
    const std::vector<Eigen::Vector3d>& points3d, const Eigen::Matrix3d& K,
    const PnpOptions& options = PnpOptions(),
    const std::optional<Rigid3d>& prior_cam_from_world = std::nullopt);

}  // namespace slamdb
