#include "estimators/pose_optimization_ceres.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <ceres/ceres.h>

#include "estimators/cost_functions.h"
#include "util/check.h"

namespace slamdb {

PoseOptimizationResult OptimizePoseMotionOnlyCeres(
    const std::vector<PoseObservation>& observations, const Eigen::Matrix3d& K,
    const Rigid3d& initial_cam_from_world,
    const PoseOptimizationOptions& options, bool converge_tightly) {
  THROW_CHECK(options.Check());
  const PinholeIntrinsics intrinsics = PinholeIntrinsics::FromK(K);
  THROW_CHECK(intrinsics.fx > 0 && intrinsics.fy > 0);

  const size_t n = observations.size();
  PoseOptimizationResult result;
  result.cam_from_world = initial_cam_from_world;
  result.inlier_mask.assign(n, 0);
  if (n < static_cast<size_t>(options.min_inliers)) {
    result.reason = PoseOptimizationFailure::kTooFewObservations;
    return result;
  }

  std::vector<double> sqrt_information(n);
  for (size_t i = 0; i < n; ++i) {
    sqrt_information[i] = std::sqrt(
        OctaveInformation(observations[i].octave, options.scale_factor));
  }

  std::vector<char> inlier(n, 1);
  const Eigen::Quaterniond q0 = initial_cam_from_world.rotation.normalized();
  std::array<double, 4> rotation = {q0.w(), q0.x(), q0.y(), q0.z()};
  std::array<double, 3> translation = {initial_cam_from_world.translation.x(),
                                       initial_cam_from_world.translation.y(),
                                       initial_cam_from_world.translation.z()};
  auto to_rigid = [&]() {
    return Rigid3d(
        Eigen::Quaterniond(rotation[0], rotation[1], rotation[2], rotation[3]),
        Eigen::Vector3d(translation[0], translation[1], translation[2]));
  };
  ceres::HuberLoss huber(options.huber_delta);
  ceres::QuaternionManifold quaternion_manifold;

  for (int round = 0; round < options.num_rounds; ++round) {
    const Rigid3d pose = to_rigid();
    ceres::Problem::Options problem_options;
    problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    ceres::LossFunction* loss =
        round < options.num_robust_rounds ? &huber : nullptr;
    int num_residuals = 0;
    for (size_t i = 0; i < n; ++i) {
      if (!inlier[i]) continue;
      if (!((pose * observations[i].point3d).z() > kMinDepth)) continue;
      problem.AddResidualBlock(PoseOnlyReprojectionErrorCostFunctor::Create(
                                   observations[i].uv, observations[i].point3d,
                                   intrinsics, sqrt_information[i]),
                               loss, rotation.data(), translation.data());
      ++num_residuals;
    }
    if (num_residuals < options.min_inliers) {
      result.reason = PoseOptimizationFailure::kTooFewInliers;
      result.cam_from_world = pose;
      return result;
    }
    problem.SetManifold(rotation.data(), &quaternion_manifold);

    ceres::Solver::Options solver_options;
    solver_options.minimizer_type = ceres::TRUST_REGION;
    solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    solver_options.num_threads = 1;
    solver_options.logging_type = ceres::SILENT;
    solver_options.minimizer_progress_to_stdout = false;
    solver_options.linear_solver_type = ceres::DENSE_QR;
    solver_options.max_num_iterations = options.iterations_per_round;
    if (converge_tightly) {
      solver_options.function_tolerance = 1e-15;
      solver_options.gradient_tolerance = 1e-15;
      solver_options.parameter_tolerance = 1e-15;
    }
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options, &problem, &summary);
    if (!summary.IsSolutionUsable()) {
      result.reason = PoseOptimizationFailure::kSolverFailed;
      result.cam_from_world = pose;
      return result;
    }

    const Rigid3d refined = to_rigid();
    for (size_t i = 0; i < n; ++i) {
      const double chi2 = ReprojectionChi2(
          K, refined, observations[i].point3d, observations[i].uv,
          observations[i].octave, options.scale_factor);
      inlier[i] = chi2 <= options.chi2_threshold ? 1 : 0;
    }
  }

  result.cam_from_world = to_rigid();
  result.inlier_mask = inlier;
  result.num_inliers =
      static_cast<int>(std::count(inlier.begin(), inlier.end(), 1));
  if (result.num_inliers < options.min_inliers) {
    result.reason = PoseOptimizationFailure::kTooFewInliers;
    return result;
  }
  result.success = true;
  return result;
}

}  // namespace slamdb
