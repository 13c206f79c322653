// The Ceres implementation of OptimizePoseMotionOnly that the hand-written
// solver replaced, kept as a reference for the agreement test and as the
// baseline of pose_optimization_bench. Not part of slamdb_estimators.
#pragma once

#include <vector>

#include "estimators/bundle_adjustment.h"

namespace slamdb {

// One Ceres problem per round (DENSE_QR Levenberg-Marquardt on the quaternion
// manifold, autodiff), the same round schedule and outlier classification as
// OptimizePoseMotionOnly. With `converge_tightly` the Ceres tolerances drop
// from their defaults (function_tolerance 1e-6, ...) to 1e-15: a reference
// for how close both solvers get to each round's minimum.
PoseOptimizationResult OptimizePoseMotionOnlyCeres(
    const std::vector<PoseObservation>& observations, const Eigen::Matrix3d& K,
    const Rigid3d& initial_cam_from_world,
    const PoseOptimizationOptions& options, bool converge_tightly);

}  // namespace slamdb
