#include "estimators/intrinsics_refinement.h"

#include <algorithm>
#include <array>
#include <limits>
#include <map>
#include <memory>
#include <optional>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "estimators/bundle_adjustment.h"
#include "estimators/ceres_solver.h"
#include "estimators/cost_functions.h"
#include "util/check.h"

namespace slamdb {
namespace {

// Image-pixel reprojection error under free pinhole intrinsics (fx fy cx cy)
// and the camera's distortion (radial-tangential or Kannala-Brandt), of which
// k1 and k2 are a parameter block (held constant unless refined) and the
// other coefficients fixed. Parameter blocks: rotation (w x y z), translation
// (3), world point (3), intrinsics (4: fx, the aspect ratio fy / fx, cx, cy),
// radial distortion (2: k1, k2).
class ImageReprojectionFunctor {
 public:
  ImageReprojectionFunctor(const Eigen::Vector2d& observed, const Camera& camera,
                           double sqrt_information)
      : observed_(observed),
        fisheye_(camera.IsFisheye()),
        p1_(camera.p1), p2_(camera.p2), k3_(camera.k3), k4_(camera.k4),
        sqrt_information_(sqrt_information) {}

  template <typename T>
  bool operator()(const T* rotation, const T* translation, const T* point,
                  const T* intrinsics, const T* radial, T* residuals) const {
    T p[3];
    ceres::UnitQuaternionRotatePoint(rotation, point, p);
    p[0] += translation[0];
    p[1] += translation[1];
    p[2] += translation[2];
    if (p[2] <= T(kMinDepth)) return false;
    T xd, yd;
    const T x = p[0] / p[2], y = p[1] / p[2];
    if (fisheye_) {
      DistortKannalaBrandt(radial[0], radial[1], T(k3_), T(k4_), x, y, &xd, &yd);
    } else {
      DistortNormalized(radial[0], radial[1], T(p1_), T(p2_), T(k3_), x, y, &xd, &yd);
    }
    residuals[0] = T(sqrt_information_) *
                   (intrinsics[0] * xd + intrinsics[2] - T(observed_.x()));
    residuals[1] = T(sqrt_information_) *
                   (intrinsics[0] * intrinsics[1] * yd + intrinsics[3] -
                    T(observed_.y()));
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& observed,
                                     const Camera& camera,
                                     double sqrt_information) {
    return new ceres::AutoDiffCostFunction<ImageReprojectionFunctor, 2, 4, 3,
                                           3, 4, 2>(
        new ImageReprojectionFunctor(observed, camera, sqrt_information));
  }

 private:
  const Eigen::Vector2d observed_;
  const bool fisheye_;
  const double p1_, p2_, k3_, k4_;
  const double sqrt_information_;
};

struct PoseBlocks {
  std::array<double, 4> rotation;  // w x y z
  std::array<double, 3> translation;
};

// Image pixel of world point x under pose and camera; nullopt behind it.
std::optional<Eigen::Vector2d> ProjectToImage(const Camera& camera,
                                              const Rigid3d& cam_from_world,
                                              const Eigen::Vector3d& x) {
  const Eigen::Vector3d p = cam_from_world * x;
  if (!(p.z() > kMinDepth)) return std::nullopt;
  return camera.NormalizedToImage(Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()));
}

// The observations that take part: known pose and point, in front, of a
// point that two poses or more observe (one view fixes a ray, not a point,
// and would make the covariance rank deficient); their count per pose.
std::vector<size_t> ObservationsTakingPart(const IntrinsicsRefinementProblem& problem,
                                           const Camera& camera,
                                           std::map<frame_t, int>* observations_per_pose) {
  std::vector<size_t> candidates;
  std::map<point3d_t, int> views_per_point;
  for (size_t i = 0; i < problem.observations.size(); ++i) {
    const IntrinsicsObservation& o = problem.observations[i];
    const auto pose = problem.poses.find(o.pose_id);
    const auto point = problem.points.find(o.point_id);
    if (pose == problem.poses.end() || point == problem.points.end()) continue;
    if (!ProjectToImage(camera, pose->second, point->second)) continue;
    candidates.push_back(i);
    ++views_per_point[o.point_id];
  }
  std::vector<size_t> used;
  for (size_t i : candidates) {
    const IntrinsicsObservation& o = problem.observations[i];
    if (views_per_point.at(o.point_id) < 2) continue;
    used.push_back(i);
    ++(*observations_per_pose)[o.pose_id];
  }
  return used;
}

// The inliers of the end among `used`, and their pixel errors before
// (`camera`, the problem's poses and points) and after (`result`'s).
void MeasureReprojection(const IntrinsicsRefinementProblem& problem, const Camera& camera,
                         const std::vector<size_t>& used,
                         const IntrinsicsRefinementOptions& options,
                         IntrinsicsRefinementResult* result) {
  double sum_before = 0, sum_after = 0;
  for (size_t i : used) {
    const IntrinsicsObservation& o = problem.observations[i];
    const std::optional<Eigen::Vector2d> after = ProjectToImage(
        result->camera, result->poses.at(o.pose_id), result->points.at(o.point_id));
    if (!after) continue;
    const double e2 = (*after - o.image_uv).squaredNorm();
    if (e2 * OctaveInformation(o.octave, options.scale_factor) >
        options.chi2_threshold) {
      continue;
    }
    const std::optional<Eigen::Vector2d> before = ProjectToImage(
        camera, problem.poses.at(o.pose_id), problem.points.at(o.point_id));
    if (!before) continue;
    ++result->num_inliers;
    sum_after += e2;
    sum_before += (*before - o.image_uv).squaredNorm();
  }
  if (result->num_inliers > 0) {
    result->initial_rms_px = std::sqrt(sum_before / result->num_inliers);
    result->final_rms_px = std::sqrt(sum_after / result->num_inliers);
  }
}

// Standard deviations of the free intrinsics (and k1, k2 when
// `refine_radial`) from the Gauss-Newton covariance at the solution of
// `ceres_problem` (its gauge makes it full rank); has_sigmas false when it
// cannot be computed.
void ComputeSigmas(const std::array<double, 4>& intrinsics, const std::array<double, 2>& radial,
                   bool refine_radial, ceres::Problem* ceres_problem,
                   IntrinsicsRefinementResult* result) {
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::SPARSE_QR;
  covariance_options.num_threads = 1;
  ceres::Covariance covariance(covariance_options);
  std::vector<std::pair<const double*, const double*>> blocks = {
      {intrinsics.data(), intrinsics.data()}};
  if (refine_radial) blocks.push_back({radial.data(), radial.data()});
  double c[16];
  double d[4];
  if (covariance.Compute(blocks, ceres_problem) &&
      covariance.GetCovarianceBlock(intrinsics.data(), intrinsics.data(), c) &&
      (!refine_radial ||
       covariance.GetCovarianceBlock(radial.data(), radial.data(), d))) {
    // fx, aspect a, cx, cy; fy = fx a, so var(fy) = a^2 var(fx) +
    // fx^2 var(a) + 2 a fx cov(fx, a).
    const double a = intrinsics[1], f = intrinsics[0];
    result->fx_sigma = std::sqrt(c[0]);
    result->fy_sigma = std::sqrt(std::max(0.0, a * a * c[0] + f * f * c[5] + 2 * a * f * c[1]));
    result->cx_sigma = std::sqrt(c[10]);
    result->cy_sigma = std::sqrt(c[15]);
    if (refine_radial) {
      result->k1_sigma = std::sqrt(d[0]);
      result->k2_sigma = std::sqrt(d[3]);
    }
    result->has_sigmas = true;
  }
}

// The gauge: pose `first` constant, and of pose `second` the largest
// component of the translation (the scale). Returns the manifold the
// problem uses, which must outlive it.
std::unique_ptr<ceres::SubsetManifold> HoldGauge(frame_t first, frame_t second,
                                                 std::map<frame_t, PoseBlocks>* poses,
                                                 ceres::Problem* ceres_problem) {
  ceres_problem->SetParameterBlockConstant(poses->at(first).rotation.data());
  ceres_problem->SetParameterBlockConstant(poses->at(first).translation.data());
  std::array<double, 3>& t = poses->at(second).translation;
  int largest = 0;
  for (int k = 1; k < 3; ++k) {
    if (std::abs(t[k]) > std::abs(t[largest])) largest = k;
  }
  auto gauge = std::make_unique<ceres::SubsetManifold>(3, std::vector<int>{largest});
  ceres_problem->SetManifold(t.data(), gauge.get());
  return gauge;
}

// Holds the aspect ratio and the principal point unless `options` refine
// them. Returns the manifold the problem uses (null: none), which must
// outlive it.
std::unique_ptr<ceres::SubsetManifold> HoldIntrinsics(const IntrinsicsRefinementOptions& options,
                                                      std::array<double, 4>* intrinsics,
                                                      ceres::Problem* ceres_problem) {
  std::vector<int> constant;
  if (!options.refine_aspect_ratio) constant.push_back(1);
  if (!options.refine_principal_point) {
    constant.push_back(2);
    constant.push_back(3);
  }
  if (constant.empty()) return nullptr;
  auto manifold = std::make_unique<ceres::SubsetManifold>(4, constant);
  ceres_problem->SetManifold(intrinsics->data(), manifold.get());
  return manifold;
}

// Solves `ceres_problem` with the points first in the elimination order
// (Schur on the poses, K and the distortion).
ceres::Solver::Summary SolvePointsFirst(std::map<frame_t, PoseBlocks>* poses,
                                        std::map<point3d_t, std::array<double, 3>>* points,
                                        std::array<double, 4>* intrinsics,
                                        std::array<double, 2>* radial, int max_iterations,
                                        ceres::Problem* ceres_problem) {
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (auto& [id, x] : *points) ordering->AddElementToGroup(x.data(), 0);
  for (auto& [id, pose] : *poses) {
    ordering->AddElementToGroup(pose.rotation.data(), 1);
    ordering->AddElementToGroup(pose.translation.data(), 1);
  }
  ordering->AddElementToGroup(intrinsics->data(), 1);
  ordering->AddElementToGroup(radial->data(), 1);

  ceres::Solver::Options solver_options;
  SetCommonSolverOptions(&solver_options);
  solver_options.max_num_iterations = max_iterations;
  solver_options.linear_solver_ordering = ordering;
  SetSchurLinearSolver(static_cast<int>(poses->size()), kMaxFreePosesForDenseSchur,
                       &solver_options);
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, ceres_problem, &summary);
  return summary;
}

// The solution's camera, poses and points into `result`.
void TakeSolution(const std::map<frame_t, PoseBlocks>& poses,
                  const std::map<point3d_t, std::array<double, 3>>& points,
                  const std::array<double, 4>& intrinsics, const std::array<double, 2>& radial,
                  IntrinsicsRefinementResult* result) {
  result->camera.fx = intrinsics[0];
  result->camera.fy = intrinsics[0] * intrinsics[1];
  result->camera.cx = intrinsics[2];
  result->camera.cy = intrinsics[3];
  result->camera.k1 = radial[0];
  result->camera.k2 = radial[1];
  for (const auto& [id, pose] : poses) {
    result->poses[id] = Rigid3d(
        Eigen::Quaterniond(pose.rotation[0], pose.rotation[1], pose.rotation[2],
                           pose.rotation[3]),
        Eigen::Vector3d(pose.translation[0], pose.translation[1],
                        pose.translation[2]));
  }
  for (const auto& [id, x] : points) {
    result->points[id] = Eigen::Vector3d(x[0], x[1], x[2]);
  }
}

}  // namespace

bool IntrinsicsRefinementOptions::Check() const {
  return scale_factor >= 1 && huber_delta > 0 && chi2_threshold > 0 &&
         max_iterations >= 1 && min_poses >= 2 && min_observations >= 1;
}

IntrinsicsRefinementResult RefineIntrinsics(
    const IntrinsicsRefinementProblem& problem, const Camera& camera,
    const IntrinsicsRefinementOptions& options) {
  THROW_CHECK(options.Check());
  THROW_CHECK_MSG(camera.Validate().empty(), camera.Validate());
  IntrinsicsRefinementResult result;
  result.camera = camera;
  result.poses = problem.poses;
  result.points = problem.points;

  std::map<frame_t, int> observations_per_pose;
  const std::vector<size_t> used =
      ObservationsTakingPart(problem, camera, &observations_per_pose);
  result.num_observations = static_cast<int>(used.size());
  if (static_cast<int>(observations_per_pose.size()) < options.min_poses) {
    result.failure = "too few poses";
    return result;
  }
  if (result.num_observations < options.min_observations) {
    result.failure = "too few observations";
    return result;
  }
  // Gauge poses: the two lowest ids that observe something.
  const frame_t first = observations_per_pose.begin()->first;
  const frame_t second = std::next(observations_per_pose.begin())->first;

  std::map<frame_t, PoseBlocks> poses;
  for (const auto& [id, n] : observations_per_pose) {
    const Rigid3d& r = problem.poses.at(id);
    const Eigen::Quaterniond q = r.rotation.normalized();
    poses[id] = {{q.w(), q.x(), q.y(), q.z()},
                 {r.translation.x(), r.translation.y(), r.translation.z()}};
  }
  std::map<point3d_t, std::array<double, 3>> points;
  for (size_t i : used) {
    const point3d_t id = problem.observations[i].point_id;
    const Eigen::Vector3d& x = problem.points.at(id);
    points.emplace(id, std::array<double, 3>{x.x(), x.y(), x.z()});
  }
  std::array<double, 4> intrinsics = {camera.fx, camera.fy / camera.fx,
                                      camera.cx, camera.cy};
  std::array<double, 2> radial = {camera.k1, camera.k2};

  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  // Not owned by the problem: declared before it, so they outlive it.
  ceres::QuaternionManifold quaternion_manifold;
  std::unique_ptr<ceres::SubsetManifold> scale_gauge;
  std::unique_ptr<ceres::SubsetManifold> intrinsics_manifold;
  ceres::HuberLoss huber(options.huber_delta);
  ceres::Problem ceres_problem(problem_options);
  for (size_t i : used) {
    const IntrinsicsObservation& o = problem.observations[i];
    PoseBlocks& pose = poses.at(o.pose_id);
    const double sqrt_information =
        std::sqrt(OctaveInformation(o.octave, options.scale_factor));
    ceres_problem.AddResidualBlock(
        ImageReprojectionFunctor::Create(o.image_uv, camera, sqrt_information),
        &huber, pose.rotation.data(), pose.translation.data(),
        points.at(o.point_id).data(), intrinsics.data(), radial.data());
  }
  if (!options.refine_radial_distortion) {
    ceres_problem.SetParameterBlockConstant(radial.data());
  }
  for (auto& [id, pose] : poses) {
    ceres_problem.SetManifold(pose.rotation.data(), &quaternion_manifold);
  }
  scale_gauge = HoldGauge(first, second, &poses, &ceres_problem);
  intrinsics_manifold = HoldIntrinsics(options, &intrinsics, &ceres_problem);

  const ceres::Solver::Summary summary = SolvePointsFirst(
      &poses, &points, &intrinsics, &radial, options.max_iterations, &ceres_problem);
  result.num_iterations = static_cast<int>(summary.iterations.size());
  if (!summary.IsSolutionUsable() || !std::isfinite(summary.final_cost) ||
      !(intrinsics[0] > 0) || !(intrinsics[1] > 0) ||
      !std::isfinite(intrinsics[2]) || !std::isfinite(intrinsics[3]) ||
      !std::isfinite(radial[0]) || !std::isfinite(radial[1])) {
    result.failure = "solver failed: " + summary.message;
    return result;
  }
  result.converged = summary.termination_type == ceres::CONVERGENCE;

  TakeSolution(poses, points, intrinsics, radial, &result);

  MeasureReprojection(problem, camera, used, options, &result);
  ComputeSigmas(intrinsics, radial, options.refine_radial_distortion, &ceres_problem,
                &result);
  result.success = true;
  return result;
}

}  // namespace slamdb
