#include "estimators/bundle_adjustment.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <ceres/ceres.h>

#include "estimators/ceres_solver.h"
#include "estimators/cost_functions.h"
#include "util/check.h"

namespace slamdb {
namespace {

bool Stopped(const std::atomic<bool>* stop) {
  return stop != nullptr && stop->load(std::memory_order_relaxed);
}

// Ends the solve after the current iteration once *stop is true; Ceres then
// keeps the parameters the last accepted step reached.
class StopCallback : public ceres::IterationCallback {
 public:
  explicit StopCallback(const std::atomic<bool>* stop) : stop_(stop) {}
  ceres::CallbackReturnType operator()(
      const ceres::IterationSummary& /*summary*/) override {
    return Stopped(stop_) ? ceres::SOLVER_TERMINATE_SUCCESSFULLY
                          : ceres::SOLVER_CONTINUE;
  }

 private:
  const std::atomic<bool>* const stop_;
};

// A pose as one Ceres parameter block: rotation (w, x, y, z) then
// translation (x, y, z), with the product of the quaternion and Euclidean
// manifolds. One 6-dof block per camera (not two) quarters the cells the
// Schur eliminator updates, under a lock each, per point.
struct PoseParams {
  std::array<double, 7> values;

  static PoseParams FromRigid(const Rigid3d& rigid) {
    const Eigen::Quaterniond q = rigid.rotation.normalized();
    return {{q.w(), q.x(), q.y(), q.z(), rigid.translation.x(),
             rigid.translation.y(), rigid.translation.z()}};
  }
  Rigid3d ToRigid() const {
    return Rigid3d(
        Eigen::Quaterniond(values[0], values[1], values[2], values[3]),
        Eigen::Vector3d(values[4], values[5], values[6]));
  }
};

// Index of `id` in the sorted, unique vector `ids` (which must contain it).
template <typename Id>
size_t IndexOf(const std::vector<Id>& ids, Id id) {
  const auto it = std::lower_bound(ids.begin(), ids.end(), id);
  return static_cast<size_t>(it - ids.begin());
}

// One observation taking part in a round of motion-only BA.
struct ActivePoseObservation {
  Eigen::Vector3d point3d;  // World frame.
  Eigen::Vector2d uv;       // Undistorted pixels.
  double information;       // 1 / sigma^2.
};

// The Gauss-Newton normal equations of the (Huber-reweighted) information-
// weighted reprojection error at one pose, in the tangent coordinates
// (omega, v) of the left perturbation
//   cam_from_world <- (Exp(omega), v) * cam_from_world,
// i.e. p_cam <- Exp(omega) * p_cam + v, whose Jacobian at 0 is
// d p_cam / d(omega, v) = [-[p_cam]_x  I].
struct PoseNormalEquations {
  Eigen::Matrix<double, 6, 6> hessian;   // J^T W J (upper triangle filled).
  Eigen::Matrix<double, 6, 1> gradient;  // J^T W r.
  double cost = 0;  // 0.5 * sum of rho(chi2) (Ceres' cost convention).
};

// Evaluates `equations` at `rotation`, `translation`. huber_delta <= 0 means
// plain least squares; otherwise each observation's weight is the IRLS
// weight rho'(chi2) of the Huber loss rho (as Ceres' corrector does for it).
// Returns false if a point is at depth <= kMinDepth or the cost is not
// finite.
bool EvaluatePoseNormalEquations(
    const std::vector<ActivePoseObservation>& active,
    const PinholeIntrinsics& intrinsics, double huber_delta,
    const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation,
    PoseNormalEquations* equations) {
  const double fx = intrinsics.fx;
  const double fy = intrinsics.fy;
  const double huber_delta_sq = huber_delta * huber_delta;
  Eigen::Matrix<double, 6, 6> hessian = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> gradient = Eigen::Matrix<double, 6, 1>::Zero();
  double cost = 0;
  for (const ActivePoseObservation& obs : active) {
    const Eigen::Vector3d p = rotation * obs.point3d + translation;
    if (!(p.z() > kMinDepth)) return false;
    const double inv_z = 1.0 / p.z();
    const double xn = p.x() * inv_z;
    const double yn = p.y() * inv_z;
    const double eu = fx * xn + intrinsics.cx - obs.uv.x();
    const double ev = fy * yn + intrinsics.cy - obs.uv.y();
    const double chi2 = obs.information * (eu * eu + ev * ev);
    double weight = obs.information;
    if (huber_delta > 0 && chi2 > huber_delta_sq) {
      const double norm = std::sqrt(chi2);
      cost += 0.5 * (2.0 * huber_delta * norm - huber_delta_sq);
      weight *= huber_delta / norm;
    } else {
      cost += 0.5 * chi2;
    }
    // The rows of d(u, v) / d(omega, v).
    const double ju[6] = {-fx * xn * yn, fx * (1.0 + xn * xn),
                          -fx * yn,      fx * inv_z,
                          0.0,           -fx * xn * inv_z};
    const double jv[6] = {
        -fy * (1.0 + yn * yn), fy * xn * yn, fy * xn, 0.0, fy * inv_z,
        -fy * yn * inv_z};
    double wju[6];
    double wjv[6];
    for (int r = 0; r < 6; ++r) {
      wju[r] = weight * ju[r];
      wjv[r] = weight * jv[r];
      gradient(r) += wju[r] * eu + wjv[r] * ev;
    }
    for (int c = 0; c < 6; ++c) {
      for (int r = 0; r <= c; ++r) {
        hessian(r, c) += wju[r] * ju[c] + wjv[r] * jv[c];
      }
    }
  }
  if (!std::isfinite(cost)) return false;
  equations->hessian = hessian;
  equations->gradient = gradient;
  equations->cost = cost;
  return true;
}

// Exp of so(3) as a unit quaternion.
Eigen::Quaterniond QuaternionExp(const Eigen::Vector3d& omega) {
  const double theta = omega.norm();
  if (theta < 1e-12) {
    return Eigen::Quaterniond(1.0, 0.5 * omega.x(), 0.5 * omega.y(),
                              0.5 * omega.z())
        .normalized();
  }
  const double s = std::sin(0.5 * theta) / theta;
  return Eigen::Quaterniond(std::cos(0.5 * theta), s * omega.x(), s * omega.y(),
                            s * omega.z());
}

// Levenberg-Marquardt on the 6-DoF pose: at most max_iterations steps
// (accepted or rejected, as Ceres counts them), Marquardt damping of the
// diagonal, Nielsen's update of the damping, steps that put a point behind
// the camera rejected. Updates `*cam_from_world` in place. Returns false only
// if the cost at the starting pose cannot be evaluated (non-finite input).
bool RefinePoseLevenbergMarquardt(
    const std::vector<ActivePoseObservation>& active,
    const PinholeIntrinsics& intrinsics, double huber_delta, int max_iterations,
    Rigid3d* cam_from_world) {
  // Ceres' defaults: the initial trust region radius 1e4 is a damping of
  // 1e-4 of the diagonal; steps with a gain ratio under 1e-3 are rejected.
  constexpr double kInitialDamping = 1e-4;
  constexpr double kMinGainRatio = 1e-3;
  constexpr double kMaxDamping = 1e32;
  constexpr double kMinDiagonal = 1e-6;
  // Converged when the step is this small relative to the pose (radians and
  // the translation's units); tighter than Ceres' parameter_tolerance 1e-8.
  constexpr double kStepTolerance = 1e-10;

  Eigen::Quaterniond rotation = cam_from_world->rotation.normalized();
  Eigen::Vector3d translation = cam_from_world->translation;
  PoseNormalEquations equations;
  if (!rotation.coeffs().allFinite() || !translation.allFinite() ||
      !EvaluatePoseNormalEquations(active, intrinsics, huber_delta,
                                   rotation.toRotationMatrix(), translation,
                                   &equations)) {
    return false;
  }

  double damping = kInitialDamping;
  double damping_factor = 2.0;
  PoseNormalEquations candidate;
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    if (equations.cost == 0) break;
    Eigen::Matrix<double, 6, 6> damped = equations.hessian;
    for (int k = 0; k < 6; ++k) {
      damped(k, k) += damping * std::max(equations.hessian(k, k), kMinDiagonal);
    }
    const Eigen::Matrix<double, 6, 1> step =
        damped.selfadjointView<Eigen::Upper>().ldlt().solve(
            -equations.gradient);
    bool accepted = false;
    if (step.allFinite()) {
      const Eigen::Vector3d omega = step.head<3>();
      const Eigen::Vector3d v = step.tail<3>();
      if (step.norm() <=
          kStepTolerance * (translation.norm() + 1.0 + kStepTolerance)) {
        break;
      }
      const Eigen::Quaterniond delta = QuaternionExp(omega);
      const Eigen::Quaterniond new_rotation = (delta * rotation).normalized();
      const Eigen::Vector3d new_translation = delta * translation + v;
      const double model_decrease =
          -(step.dot(equations.gradient) +
            0.5 * step.dot(equations.hessian.selfadjointView<Eigen::Upper>() *
                           step));
      if (model_decrease > 0 &&
          EvaluatePoseNormalEquations(active, intrinsics, huber_delta,
                                      new_rotation.toRotationMatrix(),
                                      new_translation, &candidate)) {
        const double gain = (equations.cost - candidate.cost) / model_decrease;
        if (gain > kMinGainRatio) {
          accepted = true;
          rotation = new_rotation;
          translation = new_translation;
          equations = candidate;
          const double r = 2.0 * gain - 1.0;
          damping *= std::max(1.0 / 3.0, 1.0 - r * r * r);
          damping_factor = 2.0;
        }
      }
    }
    if (!accepted) {
      damping *= damping_factor;
      damping_factor *= 2.0;
      if (damping > kMaxDamping) break;
    }
  }
  *cam_from_world = Rigid3d(rotation, translation);
  return true;
}

}  // namespace

Eigen::Vector2d ProjectToPixel(const Eigen::Matrix3d& K,
                               const Rigid3d& cam_from_world,
                               const Eigen::Vector3d& point3d, double* depth) {
  const Eigen::Vector3d p_cam = cam_from_world * point3d;
  *depth = p_cam.z();
  const double inv_z = 1.0 / p_cam.z();
  return {K(0, 0) * p_cam.x() * inv_z + K(0, 2),
          K(1, 1) * p_cam.y() * inv_z + K(1, 2)};
}

double ReprojectionChi2(const Eigen::Matrix3d& K, const Rigid3d& cam_from_world,
                        const Eigen::Vector3d& point3d,
                        const Eigen::Vector2d& observed_uv, int octave,
                        double scale_factor) {
  double depth = 0;
  const Eigen::Vector2d uv = ProjectToPixel(K, cam_from_world, point3d, &depth);
  if (!(depth > kMinDepth)) return std::numeric_limits<double>::infinity();
  return (uv - observed_uv).squaredNorm() *
         OctaveInformation(octave, scale_factor);
}

////////////////////////////////////////////////////////////////////////////////
// Motion-only BA.
////////////////////////////////////////////////////////////////////////////////

bool PoseOptimizationOptions::Check() const {
  return scale_factor >= 1.0 && chi2_threshold > 0 && huber_delta > 0 &&
         num_rounds >= 1 && iterations_per_round >= 1 &&
         num_robust_rounds >= 0 && num_robust_rounds <= num_rounds &&
         min_inliers >= 3;
}

const char* ToString(PoseOptimizationFailure reason) {
  switch (reason) {
    case PoseOptimizationFailure::kNone:
      return "none";
    case PoseOptimizationFailure::kTooFewObservations:
      return "too_few_observations";
    case PoseOptimizationFailure::kTooFewInliers:
      return "too_few_inliers";
    case PoseOptimizationFailure::kSolverFailed:
      return "solver_failed";
  }
  return "unknown";
}

PoseOptimizationResult OptimizePoseMotionOnly(
    const std::vector<PoseObservation>& observations, const Eigen::Matrix3d& K,
    const Rigid3d& initial_cam_from_world,
    const PoseOptimizationOptions& options) {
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

  std::vector<double> information(n);
  for (size_t i = 0; i < n; ++i) {
    information[i] =
        OctaveInformation(observations[i].octave, options.scale_factor);
  }

  // ORB-SLAM starts with every correspondence an inlier.
  std::vector<char> inlier(n, 1);
  Rigid3d pose(initial_cam_from_world.rotation,
               initial_cam_from_world.translation);
  std::vector<ActivePoseObservation> active;
  active.reserve(n);

  for (int round = 0; round < options.num_rounds; ++round) {
    active.clear();
    for (size_t i = 0; i < n; ++i) {
      if (!inlier[i]) continue;
      // A point behind the current pose cannot be evaluated; it sits this
      // round out and is reclassified after it.
      if (!((pose * observations[i].point3d).z() > kMinDepth)) continue;
      active.push_back(
          {observations[i].point3d, observations[i].uv, information[i]});
    }
    if (static_cast<int>(active.size()) < options.min_inliers) {
      result.reason = PoseOptimizationFailure::kTooFewInliers;
      result.cam_from_world = pose;
      return result;
    }
    const double huber_delta =
        round < options.num_robust_rounds ? options.huber_delta : 0.0;
    if (!RefinePoseLevenbergMarquardt(active, intrinsics, huber_delta,
                                      options.iterations_per_round, &pose)) {
      result.reason = PoseOptimizationFailure::kSolverFailed;
      result.cam_from_world = pose;
      return result;
    }

    // Reclassify every correspondence under the new pose: outliers may come
    // back, inliers may leave. The same test as ReprojectionChi2, with the
    // information computed once.
    for (size_t i = 0; i < n; ++i) {
      double depth = 0;
      const Eigen::Vector2d uv =
          ProjectToPixel(K, pose, observations[i].point3d, &depth);
      const double chi2 =
          depth > kMinDepth
              ? (uv - observations[i].uv).squaredNorm() * information[i]
              : std::numeric_limits<double>::infinity();
      inlier[i] = chi2 <= options.chi2_threshold ? 1 : 0;
    }
  }

  result.cam_from_world = pose;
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

////////////////////////////////////////////////////////////////////////////////
// Bundle adjustment.
////////////////////////////////////////////////////////////////////////////////

bool BundleAdjustmentOptions::Check() const {
  return scale_factor >= 1.0 && chi2_threshold > 0 && huber_delta > 0 &&
         max_iterations >= 1 && second_pass_iterations >= 1 &&
         max_free_poses_for_dense >= 0 && function_tolerance >= 0 &&
         gradient_tolerance >= 0 && parameter_tolerance >= 0;
}

const char* ToString(BundleAdjustmentFailure reason) {
  switch (reason) {
    case BundleAdjustmentFailure::kNone:
      return "none";
    case BundleAdjustmentFailure::kNothingToOptimize:
      return "nothing_to_optimize";
    case BundleAdjustmentFailure::kSolverFailed:
      return "solver_failed";
  }
  return "unknown";
}

BundleAdjustmentResult BundleAdjust(const BundleAdjustmentProblem& problem,
                                    const Eigen::Matrix3d& K,
                                    const BundleAdjustmentOptions& options) {
  THROW_CHECK(options.Check());
  const PinholeIntrinsics intrinsics = PinholeIntrinsics::FromK(K);
  THROW_CHECK(intrinsics.fx > 0 && intrinsics.fy > 0);

  BundleAdjustmentResult result;
  result.poses = problem.poses;
  result.points = problem.points;

  // Observed ids, sorted, so that the Ceres problem (and thus every floating
  // point operation) does not depend on the hash maps' iteration order.
  std::vector<frame_t> pose_ids;
  std::vector<point3d_t> point_ids;
  for (const BundleAdjustmentObservation& obs : problem.observations) {
    THROW_CHECK_MSG(problem.poses.count(obs.pose_id) > 0,
                    "observation of unknown pose " << obs.pose_id);
    THROW_CHECK_MSG(problem.points.count(obs.point_id) > 0,
                    "observation of unknown point " << obs.point_id);
    pose_ids.push_back(obs.pose_id);
    point_ids.push_back(obs.point_id);
  }
  std::sort(pose_ids.begin(), pose_ids.end());
  pose_ids.erase(std::unique(pose_ids.begin(), pose_ids.end()), pose_ids.end());
  std::sort(point_ids.begin(), point_ids.end());
  point_ids.erase(std::unique(point_ids.begin(), point_ids.end()),
                  point_ids.end());

  std::vector<char> pose_fixed(pose_ids.size());
  std::vector<char> point_fixed(point_ids.size());
  int num_fixed_poses = 0;
  int num_fixed_points = 0;
  for (size_t i = 0; i < pose_ids.size(); ++i) {
    pose_fixed[i] = problem.fixed_pose_ids.count(pose_ids[i]) > 0;
    num_fixed_poses += pose_fixed[i];
  }
  for (size_t i = 0; i < point_ids.size(); ++i) {
    point_fixed[i] = problem.fixed_point_ids.count(point_ids[i]) > 0;
    num_fixed_points += point_fixed[i];
  }
  const int num_free_poses =
      static_cast<int>(pose_ids.size()) - num_fixed_poses;
  const int num_free_points =
      static_cast<int>(point_ids.size()) - num_fixed_points;
  if (num_free_poses == 0 && num_free_points == 0) {
    result.reason = BundleAdjustmentFailure::kNothingToOptimize;
    return result;
  }
  THROW_CHECK_MSG(num_fixed_poses >= 1 || num_fixed_points >= 3,
                  "bundle adjustment needs a fixed observed pose (or three "
                  "fixed points) to hold the gauge");

  std::vector<PoseParams> pose_params(pose_ids.size());
  for (size_t i = 0; i < pose_ids.size(); ++i) {
    pose_params[i] = PoseParams::FromRigid(problem.poses.at(pose_ids[i]));
  }
  std::vector<std::array<double, 3>> point_params(point_ids.size());
  for (size_t i = 0; i < point_ids.size(); ++i) {
    const Eigen::Vector3d& x = problem.points.at(point_ids[i]);
    point_params[i] = {x.x(), x.y(), x.z()};
  }

  // Which observations take part: those whose point starts in front of the
  // camera. The rest cannot be evaluated and are outliers from the start.
  const size_t num_obs = problem.observations.size();
  std::vector<size_t> obs_pose(num_obs);
  std::vector<size_t> obs_point(num_obs);
  std::vector<char> active(num_obs, 0);
  for (size_t k = 0; k < num_obs; ++k) {
    const BundleAdjustmentObservation& obs = problem.observations[k];
    obs_pose[k] = IndexOf(pose_ids, obs.pose_id);
    obs_point[k] = IndexOf(point_ids, obs.point_id);
    const Eigen::Vector3d& x = problem.points.at(obs.point_id);
    active[k] = (problem.poses.at(obs.pose_id) * x).z() > kMinDepth;
  }

  ceres::HuberLoss huber(options.huber_delta);
  ceres::ProductManifold<ceres::QuaternionManifold, ceres::EuclideanManifold<3>>
      pose_manifold{ceres::QuaternionManifold(), ceres::EuclideanManifold<3>()};

  // Builds and solves the problem over the active observations. Returns
  // false if Ceres failed.
  auto solve = [&](bool robust, int max_iterations,
                   ceres::Solver::Summary* summary) {
    ceres::Problem::Options problem_options;
    problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem ceres_problem(problem_options);
    std::vector<char> pose_used(pose_ids.size(), 0);
    std::vector<char> point_used(point_ids.size(), 0);
    for (size_t k = 0; k < num_obs; ++k) {
      if (!active[k]) continue;
      const BundleAdjustmentObservation& obs = problem.observations[k];
      PoseParams& pose = pose_params[obs_pose[k]];
      ceres_problem.AddResidualBlock(
          ReprojectionErrorCost::Create(
              obs.uv, intrinsics,
              std::sqrt(OctaveInformation(obs.octave, options.scale_factor))),
          robust ? &huber : nullptr, pose.values.data(),
          point_params[obs_point[k]].data());
      pose_used[obs_pose[k]] = 1;
      point_used[obs_point[k]] = 1;
    }

    // Points first in the elimination order (Schur complement on poses).
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    int num_free_pose_blocks = 0;
    int num_free_point_blocks = 0;
    for (size_t i = 0; i < pose_ids.size(); ++i) {
      if (!pose_used[i]) continue;
      PoseParams& pose = pose_params[i];
      ceres_problem.SetManifold(pose.values.data(), &pose_manifold);
      if (pose_fixed[i]) {
        ceres_problem.SetParameterBlockConstant(pose.values.data());
      } else {
        ++num_free_pose_blocks;
      }
      ordering->AddElementToGroup(pose.values.data(), 1);
    }
    for (size_t i = 0; i < point_ids.size(); ++i) {
      if (!point_used[i]) continue;
      if (point_fixed[i]) {
        ceres_problem.SetParameterBlockConstant(point_params[i].data());
      } else {
        ++num_free_point_blocks;
      }
      ordering->AddElementToGroup(point_params[i].data(), 0);
    }
    if (num_free_pose_blocks == 0 && num_free_point_blocks == 0) {
      *summary = ceres::Solver::Summary();
      return true;
    }

    ceres::Solver::Options solver_options;
    SetCommonSolverOptions(&solver_options);
    solver_options.max_num_iterations = max_iterations;
    solver_options.function_tolerance = options.function_tolerance;
    solver_options.gradient_tolerance = options.gradient_tolerance;
    solver_options.parameter_tolerance = options.parameter_tolerance;
    if (num_free_pose_blocks > 0 && num_free_point_blocks > 0) {
      // The Schur complement needs both groups non-empty.
      solver_options.linear_solver_ordering = ordering;
      SetSchurLinearSolver(num_free_pose_blocks,
                           options.max_free_poses_for_dense, &solver_options);
    } else if (num_free_point_blocks > 0 &&
               ceres::IsSparseLinearAlgebraLibraryTypeAvailable(
                   ceres::SUITE_SPARSE)) {
      // Points only: a block-diagonal system.
      solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
      solver_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
    } else {
      solver_options.linear_solver_type = ceres::DENSE_QR;
    }
    StopCallback stop(options.stop);
    if (options.stop != nullptr) solver_options.callbacks.push_back(&stop);
    ceres::Solve(solver_options, &ceres_problem, summary);
    return summary->IsSolutionUsable();
  };

  ceres::Solver::Summary summary;
  bool ok = solve(/*robust=*/true, options.max_iterations, &summary);
  result.stopped = Stopped(options.stop);
  result.initial_cost = summary.initial_cost;
  result.final_cost = summary.final_cost;
  result.num_iterations = static_cast<int>(summary.iterations.size());
  result.linear_solver_used =
      ceres::LinearSolverTypeToString(summary.linear_solver_type_used);

  // The final test for every observation under the current parameters.
  auto classify = [&](std::vector<char>* outlier) {
    outlier->assign(num_obs, 0);
    for (size_t k = 0; k < num_obs; ++k) {
      const BundleAdjustmentObservation& obs = problem.observations[k];
      const std::array<double, 3>& x = point_params[obs_point[k]];
      const double chi2 =
          ReprojectionChi2(K, pose_params[obs_pose[k]].ToRigid(),
                           Eigen::Vector3d(x[0], x[1], x[2]), obs.uv,
                           obs.octave, options.scale_factor);
      (*outlier)[k] = !(chi2 <= options.chi2_threshold);
    }
  };

  std::vector<char> outlier;
  if (ok && options.second_pass_without_outliers && !result.stopped) {
    classify(&outlier);
    for (size_t k = 0; k < num_obs; ++k) {
      if (outlier[k]) active[k] = 0;
    }
    ceres::Solver::Summary second;
    ok = solve(/*robust=*/false, options.second_pass_iterations, &second);
    result.final_cost = second.final_cost;
    result.num_iterations += static_cast<int>(second.iterations.size());
    result.linear_solver_used =
        ceres::LinearSolverTypeToString(second.linear_solver_type_used);
  }
  if (!ok) {
    // result.poses and result.points still hold the input values.
    result.reason = BundleAdjustmentFailure::kSolverFailed;
    return result;
  }

  classify(&outlier);
  for (size_t k = 0; k < num_obs; ++k) {
    if (outlier[k]) result.outlier_observations.push_back(k);
  }
  for (size_t i = 0; i < pose_ids.size(); ++i) {
    if (!pose_fixed[i]) result.poses[pose_ids[i]] = pose_params[i].ToRigid();
  }
  for (size_t i = 0; i < point_ids.size(); ++i) {
    if (!point_fixed[i]) {
      const std::array<double, 3>& x = point_params[i];
      result.points[point_ids[i]] = Eigen::Vector3d(x[0], x[1], x[2]);
    }
  }
  result.success = true;
  return result;
}

}  // namespace slamdb
