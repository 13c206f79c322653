#include "estimators/bundle_adjustment.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <random>
#include <set>

#include <ceres/ceres.h>
#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include "estimators/cost_functions.h"
#include "estimators/pose_optimization_ceres.h"
#include "util/check.h"

namespace slamdb {
namespace {

Eigen::Matrix3d TestK() {
  Eigen::Matrix3d K;
  K << 500, 0, 320, 0, 510, 240, 0, 0, 1;
  return K;
}

Eigen::Vector3d RandomUnitVector(std::mt19937* rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector3d v(normal(*rng), normal(*rng), normal(*rng));
  return v.normalized();
}

// cam_from_world of a camera at `center` looking at `target` (x right, y
// down, z forward), with world +z as "up".
Rigid3d LookAt(const Eigen::Vector3d& center, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - center).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d world_from_cam;
  world_from_cam << x, y, z;
  const Eigen::Matrix3d cam_from_world = world_from_cam.transpose();
  return Rigid3d(Eigen::Quaterniond(cam_from_world),
                 -(cam_from_world * center));
}

Rigid3d Perturb(const Rigid3d& pose, double angle_deg, double translation,
                std::mt19937* rng) {
  const Eigen::Quaterniond delta(
      Eigen::AngleAxisd(angle_deg * M_PI / 180.0, RandomUnitVector(rng)));
  return Rigid3d(delta * pose.rotation,
                 pose.translation + translation * RandomUnitVector(rng));
}

Eigen::Vector3d Center(const Rigid3d& cam_from_world) {
  return cam_from_world.Inverse().translation;
}

Eigen::Vector2d Project(const Rigid3d& cam_from_world,
                        const Eigen::Vector3d& x) {
  double depth = 0;
  return ProjectToPixel(TestK(), cam_from_world, x, &depth);
}

////////////////////////////////////////////////////////////////////////////////
// Cost functions.
////////////////////////////////////////////////////////////////////////////////

// Evaluates `cost` at `params` and compares every Jacobian block with central
// finite differences of the residuals in the ambient coordinates.
void ExpectJacobiansMatchCentralDifferences(
    const ceres::CostFunction& cost, std::vector<std::vector<double>> params) {
  const std::vector<int32_t>& sizes = cost.parameter_block_sizes();
  ASSERT_EQ(sizes.size(), params.size());
  const int m = cost.num_residuals();
  std::vector<const double*> blocks;
  for (const auto& p : params) blocks.push_back(p.data());
  std::vector<double> residuals(m);
  std::vector<std::vector<double>> jacobians(params.size());
  std::vector<double*> jacobian_ptrs;
  for (size_t b = 0; b < params.size(); ++b) {
    jacobians[b].resize(m * sizes[b]);
    jacobian_ptrs.push_back(jacobians[b].data());
  }
  ASSERT_TRUE(
      cost.Evaluate(blocks.data(), residuals.data(), jacobian_ptrs.data()));

  for (size_t b = 0; b < params.size(); ++b) {
    double max_abs = 1.0;
    for (double v : jacobians[b]) max_abs = std::max(max_abs, std::abs(v));
    for (int j = 0; j < sizes[b]; ++j) {
      const double h = 1e-6 * std::max(1.0, std::abs(params[b][j]));
      std::vector<double> r_plus(m), r_minus(m);
      const double x0 = params[b][j];
      params[b][j] = x0 + h;
      blocks[b] = params[b].data();
      ASSERT_TRUE(cost.Evaluate(blocks.data(), r_plus.data(), nullptr));
      params[b][j] = x0 - h;
      ASSERT_TRUE(cost.Evaluate(blocks.data(), r_minus.data(), nullptr));
      params[b][j] = x0;
      for (int i = 0; i < m; ++i) {
        const double numeric = (r_plus[i] - r_minus[i]) / (2 * h);
        const double analytic = jacobians[b][i * sizes[b] + j];
        EXPECT_NEAR(analytic, numeric, 1e-6 * max_abs)
            << "block " << b << " coordinate " << j << " residual " << i;
      }
    }
  }
}

// The Jacobian of the residuals with respect to the rotation's tangent space
// (ambient Jacobian times the manifold's PlusJacobian) against central
// differences of r(Plus(q, delta)).
// The Jacobian of the first parameter block through `manifold`'s
// PlusJacobian equals central differences taken along the manifold.
void ExpectTangentJacobianMatches(const ceres::CostFunction& cost,
                                  std::vector<std::vector<double>> params,
                                  const ceres::Manifold& manifold) {
  const int m = cost.num_residuals();
  const int ambient = manifold.AmbientSize();
  const int tangent = manifold.TangentSize();
  ASSERT_EQ(static_cast<int>(params[0].size()), ambient);
  std::vector<const double*> blocks;
  for (const auto& p : params) blocks.push_back(p.data());
  std::vector<double> residuals(m);
  std::vector<double> jacobian_first(m * ambient);
  std::vector<double*> jacobian_ptrs(params.size(), nullptr);
  jacobian_ptrs[0] = jacobian_first.data();
  ASSERT_TRUE(
      cost.Evaluate(blocks.data(), residuals.data(), jacobian_ptrs.data()));
  std::vector<double> plus_jacobian(ambient * tangent);
  ASSERT_TRUE(manifold.PlusJacobian(params[0].data(), plus_jacobian.data()));
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic,
                                 Eigen::RowMajor>;
  const Eigen::Map<const RowMajor> j_ambient(jacobian_first.data(), m, ambient);
  const Eigen::Map<const RowMajor> j_plus(plus_jacobian.data(), ambient,
                                          tangent);
  const Eigen::MatrixXd j_tangent = j_ambient * j_plus;

  const std::vector<double> x0 = params[0];
  const double h = 1e-6;
  for (int j = 0; j < tangent; ++j) {
    std::vector<double> delta(tangent, 0.0);
    std::vector<double> r_plus(m), r_minus(m);
    delta[j] = h;
    ASSERT_TRUE(manifold.Plus(x0.data(), delta.data(), params[0].data()));
    ASSERT_TRUE(cost.Evaluate(blocks.data(), r_plus.data(), nullptr));
    delta[j] = -h;
    ASSERT_TRUE(manifold.Plus(x0.data(), delta.data(), params[0].data()));
    ASSERT_TRUE(cost.Evaluate(blocks.data(), r_minus.data(), nullptr));
    params[0] = x0;
    for (int i = 0; i < m; ++i) {
      EXPECT_NEAR(j_tangent(i, j), (r_plus[i] - r_minus[i]) / (2 * h),
                  1e-6 * std::max(1.0, j_tangent.cwiseAbs().maxCoeff()));
    }
  }
}

std::vector<double> RotationParams(const Rigid3d& pose) {
  const Eigen::Quaterniond q = pose.rotation;
  return {q.w(), q.x(), q.y(), q.z()};
}
std::vector<double> Vec3Params(const Eigen::Vector3d& v) {
  return {v.x(), v.y(), v.z()};
}
// The 7-value pose block of ReprojectionErrorCost.
std::vector<double> PoseParams(const Rigid3d& pose) {
  std::vector<double> p = RotationParams(pose);
  p.insert(p.end(), {pose.translation.x(), pose.translation.y(),
                     pose.translation.z()});
  return p;
}

TEST(CostFunctions, ResidualIsWeightedPixelErrorOfTheProjection) {
  std::mt19937 rng(1);
  const Rigid3d pose = Perturb(Rigid3d(), 30, 0.5, &rng);
  const Eigen::Vector3d x(0.3, -0.2, 5.0);
  const Eigen::Vector2d observed = Project(pose, x) + Eigen::Vector2d(1.5, -2);
  const double sqrt_info = 0.7;
  std::unique_ptr<ceres::CostFunction> full(
      ReprojectionErrorCost::Create(
          observed, PinholeIntrinsics::FromK(TestK()), sqrt_info));
  std::unique_ptr<ceres::CostFunction> pose_only(
      PoseOnlyReprojectionErrorCostFunctor::Create(
          observed, x, PinholeIntrinsics::FromK(TestK()), sqrt_info));
  const std::vector<double> q = RotationParams(pose);
  const std::vector<double> t = Vec3Params(pose.translation);
  const std::vector<double> qt = PoseParams(pose);
  const std::vector<double> p = Vec3Params(x);
  double r[2];
  const double* full_blocks[2] = {qt.data(), p.data()};
  ASSERT_TRUE(full->Evaluate(full_blocks, r, nullptr));
  EXPECT_NEAR(r[0], -1.5 * sqrt_info, 1e-9);
  EXPECT_NEAR(r[1], 2.0 * sqrt_info, 1e-9);
  const double* blocks[2] = {q.data(), t.data()};
  ASSERT_TRUE(pose_only->Evaluate(blocks, r, nullptr));
  EXPECT_NEAR(r[0], -1.5 * sqrt_info, 1e-9);
  EXPECT_NEAR(r[1], 2.0 * sqrt_info, 1e-9);
}

TEST(CostFunctions, ReprojectionErrorJacobianMatchesCentralDifferences) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 10; ++trial) {
    const Rigid3d pose = Perturb(Rigid3d(), 40, 1.0, &rng);
    // A point 3-8 m in front of the camera, observed 2 px off.
    std::uniform_real_distribution<double> uni(-1.0, 1.0);
    const Eigen::Vector3d p_cam(uni(rng), uni(rng), 5.5 + 2.5 * uni(rng));
    const Eigen::Vector3d x = pose.Inverse() * p_cam;
    const Eigen::Vector2d observed = Project(pose, x) + Eigen::Vector2d(2, -1);
    std::unique_ptr<ceres::CostFunction> cost(
        ReprojectionErrorCost::Create(
            observed, PinholeIntrinsics::FromK(TestK()), 1.0 / 1.44));
    // Off the unit sphere too: the quaternion is normalized before use.
    std::vector<double> pose_params = PoseParams(pose);
    if (trial % 2 == 1) {
      for (int k = 0; k < 4; ++k) pose_params[k] *= 1.7;
    }
    const std::vector<std::vector<double>> params = {pose_params,
                                                     Vec3Params(x)};
    ExpectJacobiansMatchCentralDifferences(*cost, params);
    if (trial % 2 == 0) {
      ExpectTangentJacobianMatches(
          *cost, params,
          ceres::ProductManifold<ceres::QuaternionManifold,
                                 ceres::EuclideanManifold<3>>(
              ceres::QuaternionManifold(), ceres::EuclideanManifold<3>()));
    }
  }
}

TEST(CostFunctions, PoseOnlyJacobianMatchesCentralDifferences) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 10; ++trial) {
    const Rigid3d pose = Perturb(Rigid3d(), 40, 1.0, &rng);
    std::uniform_real_distribution<double> uni(-1.0, 1.0);
    const Eigen::Vector3d p_cam(uni(rng), uni(rng), 5.5 + 2.5 * uni(rng));
    const Eigen::Vector3d x = pose.Inverse() * p_cam;
    const Eigen::Vector2d observed = Project(pose, x) + Eigen::Vector2d(-3, 1);
    std::unique_ptr<ceres::CostFunction> cost(
        PoseOnlyReprojectionErrorCostFunctor::Create(
            observed, x, PinholeIntrinsics::FromK(TestK()), 1.0));
    const std::vector<std::vector<double>> params = {
        RotationParams(pose), Vec3Params(pose.translation)};
    ExpectJacobiansMatchCentralDifferences(*cost, params);
    ExpectTangentJacobianMatches(*cost, params, ceres::QuaternionManifold());
  }
}

TEST(CostFunctions, EvaluationFailsBehindTheCamera) {
  std::unique_ptr<ceres::CostFunction> cost(
      ReprojectionErrorCost::Create(
          Eigen::Vector2d(320, 240), PinholeIntrinsics::FromK(TestK()), 1.0));
  const std::vector<double> qt = {1, 0, 0, 0, 0, 0, 0};
  const std::vector<double> p = {0.1, 0.1, -2.0};
  const double* blocks[2] = {qt.data(), p.data()};
  double r[2];
  EXPECT_FALSE(cost->Evaluate(blocks, r, nullptr));
}

////////////////////////////////////////////////////////////////////////////////
// Motion-only BA.
////////////////////////////////////////////////////////////////////////////////

struct PoseScene {
  Rigid3d cam_from_world;
  std::vector<PoseObservation> observations;
  std::vector<char> is_outlier;
};

// Points 4-8 m in front of a random camera, observed at random octaves with
// 0.5 px * scale^octave noise; a fraction displaced by 15-40 sigma.
PoseScene MakePoseScene(int num_points, double outlier_ratio, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.5);
  std::uniform_int_distribution<int> octave_dist(0, 3);
  PoseScene scene;
  scene.cam_from_world = Perturb(Rigid3d(), 60, 3.0, &rng);
  const Rigid3d world_from_cam = scene.cam_from_world.Inverse();
  for (int i = 0; i < num_points; ++i) {
    const double z = 4.0 + 4.0 * uni(rng);
    const Eigen::Vector2d uv_true(20 + 600 * uni(rng), 20 + 440 * uni(rng));
    const Eigen::Vector3d p_cam((uv_true.x() - 320) / 500 * z,
                                (uv_true.y() - 240) / 510 * z, z);
    PoseObservation obs;
    obs.point3d = world_from_cam * p_cam;
    obs.octave = octave_dist(rng);
    const double sigma = std::pow(1.2, obs.octave);
    obs.uv = uv_true + sigma * Eigen::Vector2d(noise(rng), noise(rng));
    const bool outlier = uni(rng) < outlier_ratio;
    if (outlier) {
      const double angle = 2 * M_PI * uni(rng);
      obs.uv += sigma * (15 + 25 * uni(rng)) *
                Eigen::Vector2d(std::cos(angle), std::sin(angle));
    }
    scene.observations.push_back(obs);
    scene.is_outlier.push_back(outlier);
  }
  return scene;
}

TEST(OptimizePoseMotionOnly, ConvergesFromPerturbedStartAndRejectsOutliers) {
  for (uint32_t seed = 10; seed < 15; ++seed) {
    const PoseScene scene = MakePoseScene(200, 0.2, seed);
    std::mt19937 rng(seed);
    const Rigid3d start = Perturb(scene.cam_from_world, 2.0, 0.2, &rng);
    const PoseOptimizationResult result =
        OptimizePoseMotionOnly(scene.observations, TestK(), start);
    ASSERT_TRUE(result.success) << ToString(result.reason);
    EXPECT_LT(RotationAngleDeg(result.cam_from_world.rotation,
                               scene.cam_from_world.rotation),
              0.1);
    // Scene depth 4-8 m: 1% is 6 cm.
    EXPECT_LT(
        (Center(result.cam_from_world) - Center(scene.cam_from_world)).norm(),
        0.06);
    ASSERT_EQ(result.inlier_mask.size(), scene.observations.size());
    int num_true_inliers = 0;
    for (size_t i = 0; i < scene.observations.size(); ++i) {
      if (scene.is_outlier[i]) {
        EXPECT_EQ(result.inlier_mask[i], 0) << "outlier " << i << " kept";
      } else {
        ++num_true_inliers;
        EXPECT_EQ(result.inlier_mask[i], 1) << "inlier " << i << " rejected";
      }
    }
    EXPECT_EQ(result.num_inliers, num_true_inliers);
    EXPECT_EQ(result.num_inliers, std::count(result.inlier_mask.begin(),
                                             result.inlier_mask.end(), 1));
  }
}

TEST(OptimizePoseMotionOnly, RecoversFromAStartWhereEveryPointIsAnOutlier) {
  const PoseScene scene = MakePoseScene(150, 0.1, 20);
  std::mt19937 rng(21);
  const Rigid3d start = Perturb(scene.cam_from_world, 4.0, 0.3, &rng);
  int initially_failing = 0;
  for (const PoseObservation& obs : scene.observations) {
    initially_failing += ReprojectionChi2(TestK(), start, obs.point3d, obs.uv,
                                          obs.octave, 1.2) > 5.991;
  }
  ASSERT_GT(initially_failing, 140);
  const PoseOptimizationResult result =
      OptimizePoseMotionOnly(scene.observations, TestK(), start);
  ASSERT_TRUE(result.success);
  EXPECT_LT(RotationAngleDeg(result.cam_from_world.rotation,
                             scene.cam_from_world.rotation),
            0.1);
  for (size_t i = 0; i < scene.observations.size(); ++i) {
    EXPECT_EQ(result.inlier_mask[i], scene.is_outlier[i] ? 0 : 1) << i;
  }
}

TEST(OptimizePoseMotionOnly, WeightsErrorsByOctave) {
  PoseScene scene = MakePoseScene(100, 0.0, 30);
  // Exact observations, then the same 3 px error at octave 0 (chi2 = 9 >
  // 5.991: outlier) and at octave 4 (chi2 = 9 / 1.2^8 = 2.1: inlier).
  for (PoseObservation& obs : scene.observations) {
    obs.octave = 0;
    obs.uv = Project(scene.cam_from_world, obs.point3d);
  }
  PoseObservation off = scene.observations[0];
  off.uv += Eigen::Vector2d(3.0, 0.0);
  off.octave = 0;
  scene.observations.push_back(off);
  off = scene.observations[1];
  off.uv += Eigen::Vector2d(0.0, 3.0);
  off.octave = 4;
  scene.observations.push_back(off);

  const PoseOptimizationResult result =
      OptimizePoseMotionOnly(scene.observations, TestK(), scene.cam_from_world);
  ASSERT_TRUE(result.success);
  EXPECT_EQ(result.inlier_mask[100], 0);
  EXPECT_EQ(result.inlier_mask[101], 1);
  EXPECT_EQ(result.num_inliers, 101);
}

TEST(OptimizePoseMotionOnly, FailsWithTooFewObservations) {
  const PoseScene scene = MakePoseScene(2, 0.0, 40);
  const PoseOptimizationResult result =
      OptimizePoseMotionOnly(scene.observations, TestK(), scene.cam_from_world);
  EXPECT_FALSE(result.success);
  EXPECT_EQ(result.reason, PoseOptimizationFailure::kTooFewObservations);
  EXPECT_EQ(result.num_inliers, 0);
}

TEST(OptimizePoseMotionOnly, FailsWhenNothingFits) {
  // Every observation is an outlier: the rounds run out of inliers.
  PoseScene scene = MakePoseScene(50, 1.0, 41);
  PoseOptimizationOptions options;
  options.min_inliers = 10;
  const PoseOptimizationResult result = OptimizePoseMotionOnly(
      scene.observations, TestK(), scene.cam_from_world, options);
  EXPECT_FALSE(result.success);
  EXPECT_EQ(result.reason, PoseOptimizationFailure::kTooFewInliers);
}

TEST(OptimizePoseMotionOnly, IsDeterministic) {
  const PoseScene scene = MakePoseScene(150, 0.2, 50);
  std::mt19937 rng(51);
  const Rigid3d start = Perturb(scene.cam_from_world, 2.0, 0.2, &rng);
  const PoseOptimizationResult a =
      OptimizePoseMotionOnly(scene.observations, TestK(), start);
  const PoseOptimizationResult b =
      OptimizePoseMotionOnly(scene.observations, TestK(), start);
  EXPECT_EQ(a.cam_from_world.rotation.coeffs(),
            b.cam_from_world.rotation.coeffs());
  EXPECT_EQ(a.cam_from_world.translation, b.cam_from_world.translation);
  EXPECT_EQ(a.inlier_mask, b.inlier_mask);
}

TEST(OptimizePoseMotionOnly, RejectsInvalidOptions) {
  const PoseScene scene = MakePoseScene(20, 0.0, 60);
  PoseOptimizationOptions options;
  options.num_robust_rounds = options.num_rounds + 1;
  EXPECT_THROW(OptimizePoseMotionOnly(scene.observations, TestK(),
                                      scene.cam_from_world, options),
               CheckError);
}

TEST(OptimizePoseMotionOnly, AgreesWithTheCeresReference) {
  // Every schedule: Huber then plain rounds, Huber throughout, never Huber.
  for (const int num_robust_rounds : {3, 4, 0}) {
    for (uint32_t seed = 100; seed < 110; ++seed) {
      const int num_points = 100 + 50 * static_cast<int>(seed - 100);
      const PoseScene scene = MakePoseScene(num_points, 0.2, seed);
      std::mt19937 rng(seed);
      const Rigid3d start = Perturb(scene.cam_from_world, 2.0, 0.2, &rng);
      PoseOptimizationOptions options;
      options.num_robust_rounds = num_robust_rounds;
      const PoseOptimizationResult fast =
          OptimizePoseMotionOnly(scene.observations, TestK(), start, options);
      const PoseOptimizationResult reference = OptimizePoseMotionOnlyCeres(
          scene.observations, TestK(), start, options, /*converge_tightly=*/true);
      ASSERT_TRUE(reference.success) << seed;
      ASSERT_TRUE(fast.success) << seed << " " << ToString(fast.reason);
      EXPECT_LT(fast.cam_from_world.rotation.angularDistance(
                    reference.cam_from_world.rotation),
                1e-6)
          << seed << " robust rounds " << num_robust_rounds;
      EXPECT_LT((fast.cam_from_world.translation -
                 reference.cam_from_world.translation)
                    .norm(),
                1e-6)
          << seed << " robust rounds " << num_robust_rounds;
      EXPECT_EQ(fast.inlier_mask, reference.inlier_mask) << seed;
      EXPECT_EQ(fast.num_inliers, reference.num_inliers) << seed;
    }
  }
}

TEST(OptimizePoseMotionOnly, LastRoundEndsAtAStationaryPoint) {
  // After the final (plain least squares) round the gradient of the weighted
  // squared error over the inliers vanishes: central differences of the cost
  // along the left perturbation.
  const PoseScene scene = MakePoseScene(300, 0.2, 120);
  std::mt19937 rng(121);
  const Rigid3d start = Perturb(scene.cam_from_world, 2.0, 0.2, &rng);
  const PoseOptimizationResult result =
      OptimizePoseMotionOnly(scene.observations, TestK(), start);
  ASSERT_TRUE(result.success);
  auto cost = [&](const Rigid3d& pose) {
    double sum = 0;
    for (size_t i = 0; i < scene.observations.size(); ++i) {
      if (!result.inlier_mask[i]) continue;
      const PoseObservation& obs = scene.observations[i];
      sum +=
          ReprojectionChi2(TestK(), pose, obs.point3d, obs.uv, obs.octave, 1.2);
    }
    return 0.5 * sum;
  };
  // The inliers after the last round are the ones it optimized over unless
  // the reclassification changed them; then this test would be meaningless.
  const PoseOptimizationResult again = OptimizePoseMotionOnly(
      scene.observations, TestK(), result.cam_from_world);
  ASSERT_EQ(again.inlier_mask, result.inlier_mask);
  const double h = 1e-6;
  for (int k = 0; k < 6; ++k) {
    Eigen::Matrix<double, 6, 1> delta = Eigen::Matrix<double, 6, 1>::Zero();
    delta(k) = h;
    auto plus = [&](const Eigen::Matrix<double, 6, 1>& d) {
      const Eigen::Vector3d omega = d.head<3>();
      const Eigen::Quaterniond q(Eigen::AngleAxisd(
          omega.norm(),
          omega.norm() > 0 ? omega.normalized() : Eigen::Vector3d::UnitX()));
      return Rigid3d(q * result.cam_from_world.rotation,
                     q * result.cam_from_world.translation + d.tail<3>());
    };
    const double gradient = (cost(plus(delta)) - cost(plus(-delta))) / (2 * h);
    // The cost is about 300 * 0.8 * 1 (chi2 of 2 DOF / 2); its curvature
    // along a unit rotation is ~1e7, so a pose 1e-9 off the minimum gives a
    // gradient of ~1e-2.
    EXPECT_LT(std::abs(gradient), 1e-1) << "coordinate " << k;
  }
}

////////////////////////////////////////////////////////////////////////////////
// Bundle adjustment.
////////////////////////////////////////////////////////////////////////////////

struct BaScene {
  std::unordered_map<frame_t, Rigid3d> poses;  // Ground truth.
  std::unordered_map<point3d_t, Eigen::Vector3d> points;
  std::vector<BundleAdjustmentObservation> observations;
  std::set<size_t> outliers;  // Indices of displaced observations.
};

// A ring of cameras around a cloud of points in a 5 m cube at the origin;
// each camera observes the points that project into its 640x480 image, at a
// random octave with 0.5 px * scale^octave noise. Only points seen by at
// least two cameras are kept. A fraction of the observations is displaced by
// 10-25 sigma (outliers).
BaScene MakeRingScene(int num_cameras, int num_points, double radius,
                      double outlier_ratio, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.5);
  std::uniform_int_distribution<int> octave_dist(0, 3);
  BaScene scene;
  for (int c = 0; c < num_cameras; ++c) {
    const double angle = 2 * M_PI * c / num_cameras;
    const Eigen::Vector3d center(radius * std::cos(angle),
                                 radius * std::sin(angle), 0.5 * uni(rng));
    scene.poses[100 + c] =
        LookAt(center, Eigen::Vector3d(0, 0, 0.1 * uni(rng)));
  }
  point3d_t next_id = 1000;
  while (static_cast<int>(scene.points.size()) < num_points) {
    const Eigen::Vector3d x(2.5 * uni(rng), 2.5 * uni(rng), 2.5 * uni(rng));
    std::vector<BundleAdjustmentObservation> seen;
    for (int c = 0; c < num_cameras; ++c) {
      const Rigid3d& pose = scene.poses.at(100 + c);
      double depth = 0;
      const Eigen::Vector2d uv = ProjectToPixel(TestK(), pose, x, &depth);
      if (depth < 0.5 || uv.x() < 0 || uv.x() > 640 || uv.y() < 0 ||
          uv.y() > 480) {
        continue;
      }
      BundleAdjustmentObservation obs;
      obs.pose_id = 100 + c;
      obs.point_id = next_id;
      obs.octave = octave_dist(rng);
      const double sigma = std::pow(1.2, obs.octave);
      obs.uv = uv + sigma * Eigen::Vector2d(noise(rng), noise(rng));
      seen.push_back(obs);
    }
    if (seen.size() < 2) continue;
    scene.points[next_id++] = x;
    // At most one outlier per point, and only where at least three good
    // observations outvote it.
    bool has_outlier = false;
    for (BundleAdjustmentObservation& obs : seen) {
      if (seen.size() >= 4 && !has_outlier &&
          0.5 * (uni(rng) + 1) < outlier_ratio) {
        const double a = M_PI * uni(rng);
        obs.uv += std::pow(1.2, obs.octave) * (17.5 + 7.5 * uni(rng)) *
                  Eigen::Vector2d(std::cos(a), std::sin(a));
        scene.outliers.insert(scene.observations.size());
        has_outlier = true;
      }
      scene.observations.push_back(obs);
    }
  }
  return scene;
}

// The problem with every pose and point perturbed except the fixed poses.
BundleAdjustmentProblem PerturbedProblem(const BaScene& scene,
                                         const std::set<frame_t>& fixed,
                                         uint32_t seed) {
  std::mt19937 rng(seed);
  BundleAdjustmentProblem problem;
  std::vector<frame_t> pose_ids;
  for (const auto& [id, pose] : scene.poses) pose_ids.push_back(id);
  std::sort(pose_ids.begin(), pose_ids.end());
  for (frame_t id : pose_ids) {
    const Rigid3d& pose = scene.poses.at(id);
    problem.poses[id] = fixed.count(id) ? pose : Perturb(pose, 1.0, 0.1, &rng);
  }
  std::vector<point3d_t> point_ids;
  for (const auto& [id, x] : scene.points) point_ids.push_back(id);
  std::sort(point_ids.begin(), point_ids.end());
  std::normal_distribution<double> noise(0.0, 0.05);
  for (point3d_t id : point_ids) {
    problem.points[id] = scene.points.at(id) +
                         Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  }
  problem.fixed_pose_ids.insert(fixed.begin(), fixed.end());
  problem.observations = scene.observations;
  return problem;
}

// RMS of the information-weighted residual components over the inliers.
double WeightedRms(const BundleAdjustmentProblem& problem,
                   const std::unordered_map<frame_t, Rigid3d>& poses,
                   const std::unordered_map<point3d_t, Eigen::Vector3d>& points,
                   const std::set<size_t>& skip) {
  double sum = 0;
  int count = 0;
  for (size_t k = 0; k < problem.observations.size(); ++k) {
    if (skip.count(k)) continue;
    const BundleAdjustmentObservation& obs = problem.observations[k];
    sum += ReprojectionChi2(TestK(), poses.at(obs.pose_id),
                            points.at(obs.point_id), obs.uv, obs.octave, 1.2);
    count += 2;
  }
  return std::sqrt(sum / count);
}

// Geometry errors of `estimate` against the truth after the similarity that
// is free when only `anchor` is fixed: a scaling about the anchor's center.
struct GeometryErrors {
  double scale = 1;
  double max_rotation_deg = 0;
  double max_center_error = 0;
  double rms_point_error = 0;
};

GeometryErrors CompareUpToScale(
    const BaScene& truth, frame_t anchor,
    const std::unordered_map<frame_t, Rigid3d>& poses,
    const std::unordered_map<point3d_t, Eigen::Vector3d>& points,
    bool estimate_scale) {
  const Eigen::Vector3d c0 = Center(truth.poses.at(anchor));
  double num = 0, den = 0;
  for (const auto& [id, pose] : truth.poses) {
    const Eigen::Vector3d d_true = Center(pose) - c0;
    num += (Center(poses.at(id)) - c0).dot(d_true);
    den += d_true.squaredNorm();
  }
  GeometryErrors errors;
  errors.scale = estimate_scale ? num / den : 1.0;
  for (const auto& [id, pose] : truth.poses) {
    errors.max_rotation_deg =
        std::max(errors.max_rotation_deg,
                 RotationAngleDeg(poses.at(id).rotation, pose.rotation));
    const Eigen::Vector3d expected = c0 + errors.scale * (Center(pose) - c0);
    errors.max_center_error = std::max(
        errors.max_center_error, (Center(poses.at(id)) - expected).norm());
  }
  double sum = 0;
  for (const auto& [id, x] : truth.points) {
    sum += (points.at(id) - (c0 + errors.scale * (x - c0))).squaredNorm();
  }
  errors.rms_point_error = std::sqrt(sum / truth.points.size());
  return errors;
}

// Every injected outlier is reported. Other reports are allowed only as
// collateral: observations of a point that also has an injected outlier
// (which pulled it), at most max_collateral of them.
void ExpectReportedOutliers(const BaScene& scene,
                            const BundleAdjustmentProblem& problem,
                            const BundleAdjustmentResult& result,
                            int max_collateral = 3) {
  const std::set<size_t> reported(result.outlier_observations.begin(),
                                  result.outlier_observations.end());
  std::set<point3d_t> corrupted_points;
  for (size_t k : scene.outliers) {
    EXPECT_EQ(reported.count(k), 1u) << "outlier " << k << " not reported";
    corrupted_points.insert(problem.observations[k].point_id);
  }
  int collateral = 0;
  for (size_t k : reported) {
    if (scene.outliers.count(k)) continue;
    const BundleAdjustmentObservation& obs = problem.observations[k];
    EXPECT_EQ(corrupted_points.count(obs.point_id), 1u)
        << "inlier " << k << " of a clean point reported";
    ++collateral;
  }
  EXPECT_LE(collateral, max_collateral);
}

// Rotation tolerance of the BA tests. Their noise floor (the Cramer-Rao
// bound of one camera's rotation seeing 200 points of the 5 m cube at 0.5 px)
// is about 0.03 deg; the perturbed start is 1 deg off.
constexpr double kMaxRotationErrorDeg = 0.15;

BundleAdjustmentOptions ConvergedOptions() {
  BundleAdjustmentOptions options;
  options.max_iterations = 50;
  return options;
}

TEST(BundleAdjust, CameraRingFirstPoseFixedRecoversGeometryUpToScale) {
  const BaScene scene = MakeRingScene(8, 400, 6.0, 0.0, 70);
  const BundleAdjustmentProblem problem = PerturbedProblem(scene, {100}, 71);
  const double initial_rms =
      WeightedRms(problem, problem.poses, problem.points, {});
  const BundleAdjustmentResult result =
      BundleAdjust(problem, TestK(), ConvergedOptions());
  ASSERT_TRUE(result.success) << ToString(result.reason);
  EXPECT_LT(result.final_cost, result.initial_cost);
  const double final_rms =
      WeightedRms(problem, result.poses, result.points, {});
  EXPECT_GT(initial_rms, 5.0);
  // The noise is 0.5 (weighted) per component.
  EXPECT_LT(final_rms, 0.55);
  EXPECT_TRUE(result.outlier_observations.empty());
  // The fixed pose did not move.
  EXPECT_EQ(result.poses.at(100).translation,
            problem.poses.at(100).translation);

  const GeometryErrors errors = CompareUpToScale(
      scene, 100, result.poses, result.points, /*estimate_scale=*/true);
  EXPECT_NEAR(errors.scale, 1.0, 0.1);
  EXPECT_LT(errors.max_rotation_deg, kMaxRotationErrorDeg);
  EXPECT_LT(errors.max_center_error, 0.01 * 6.0);
  EXPECT_LT(errors.rms_point_error, 0.01 * 2.5);
}

TEST(BundleAdjust, CameraRingTwoFixedPosesRecoversMetricGeometry) {
  const BaScene scene = MakeRingScene(8, 400, 6.0, 0.0, 72);
  const BundleAdjustmentProblem problem =
      PerturbedProblem(scene, {100, 101}, 73);
  const BundleAdjustmentResult result =
      BundleAdjust(problem, TestK(), ConvergedOptions());
  ASSERT_TRUE(result.success);
  EXPECT_LT(WeightedRms(problem, result.poses, result.points, {}), 0.55);
  const GeometryErrors errors = CompareUpToScale(
      scene, 100, result.poses, result.points, /*estimate_scale=*/false);
  EXPECT_LT(errors.max_rotation_deg, kMaxRotationErrorDeg);
  EXPECT_LT(errors.max_center_error, 0.01 * 6.0);
  EXPECT_LT(errors.rms_point_error, 0.01 * 2.5);
}

TEST(BundleAdjust, ReportsInjectedOutliers) {
  const BaScene scene = MakeRingScene(8, 400, 6.0, 0.03, 74);
  ASSERT_GT(scene.outliers.size(), 10u);
  const BundleAdjustmentProblem problem = PerturbedProblem(scene, {100}, 75);
  const BundleAdjustmentResult result =
      BundleAdjust(problem, TestK(), ConvergedOptions());
  ASSERT_TRUE(result.success);
  ExpectReportedOutliers(scene, problem, result);
  EXPECT_TRUE(std::is_sorted(result.outlier_observations.begin(),
                             result.outlier_observations.end()));
  EXPECT_LT(WeightedRms(problem, result.poses, result.points, scene.outliers),
            0.55);
  const GeometryErrors errors = CompareUpToScale(
      scene, 100, result.poses, result.points, /*estimate_scale=*/true);
  EXPECT_LT(errors.max_rotation_deg, kMaxRotationErrorDeg);
  EXPECT_LT(errors.max_center_error, 0.01 * 6.0);
}

TEST(BundleAdjust, SecondPassWithoutOutliers) {
  const BaScene scene = MakeRingScene(6, 150, 6.0, 0.03, 76);
  const BundleAdjustmentProblem problem = PerturbedProblem(scene, {100}, 77);
  BundleAdjustmentOptions options = ConvergedOptions();
  options.second_pass_without_outliers = true;
  const BundleAdjustmentResult result = BundleAdjust(problem, TestK(), options);
  ASSERT_TRUE(result.success);
  ExpectReportedOutliers(scene, problem, result);
  EXPECT_LT(WeightedRms(problem, result.poses, result.points, scene.outliers),
            0.55);
}

// The stop flag (ORB-SLAM's pbStopFlag): raised, the solve ends after its
// first iteration with what it reached and no second pass; lowered, the
// result is the one without a flag.
TEST(BundleAdjust, StopFlagEndsTheSolveEarly) {
  const BaScene scene = MakeRingScene(6, 150, 6.0, 0.03, 76);
  const BundleAdjustmentProblem problem = PerturbedProblem(scene, {100}, 77);
  BundleAdjustmentOptions options = ConvergedOptions();
  options.second_pass_without_outliers = true;
  const BundleAdjustmentResult full = BundleAdjust(problem, TestK(), options);
  ASSERT_TRUE(full.success);
  EXPECT_FALSE(full.stopped);
  ASSERT_GT(full.num_iterations, 3);

  std::atomic<bool> stop{false};
  options.stop = &stop;
  const BundleAdjustmentResult lowered = BundleAdjust(problem, TestK(), options);
  EXPECT_FALSE(lowered.stopped);
  EXPECT_EQ(lowered.num_iterations, full.num_iterations);
  EXPECT_EQ(lowered.final_cost, full.final_cost);

  stop = true;
  const BundleAdjustmentResult raised = BundleAdjust(problem, TestK(), options);
  ASSERT_TRUE(raised.success);
  EXPECT_TRUE(raised.stopped);
  EXPECT_LE(raised.num_iterations, 2);  // Ceres' iteration 0 and at most one step.
  EXPECT_LT(raised.final_cost, raised.initial_cost * 1.0000001);
  EXPECT_GT(raised.final_cost, full.final_cost);
}

TEST(BundleAdjust, TwoViewInitializationWithFirstPoseFixed) {
  // Two cameras 1 m apart looking at points 4-8 m away, as after a
  // two-view initialization; only the first pose is fixed, so the scale is
  // free and the geometry is compared up to it.
  std::mt19937 rng(80);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.5);
  BaScene scene;
  scene.poses[0] = Rigid3d();
  scene.poses[1] =
      LookAt(Eigen::Vector3d(1.0, 0.1, 0.0), Eigen::Vector3d(0.2, 0.0, 6.0));
  for (int p = 0; p < 150; ++p) {
    const double z = 4.0 + 4.0 * uni(rng);
    scene.points[p] =
        Eigen::Vector3d((uni(rng) - 0.5) * z, (uni(rng) - 0.5) * z, z);
    for (frame_t c = 0; c < 2; ++c) {
      BundleAdjustmentObservation obs;
      obs.pose_id = c;
      obs.point_id = p;
      obs.uv = Project(scene.poses.at(c), scene.points.at(p)) +
               Eigen::Vector2d(noise(rng), noise(rng));
      scene.observations.push_back(obs);
    }
  }
  const BundleAdjustmentProblem problem = PerturbedProblem(scene, {0}, 81);
  const BundleAdjustmentResult result =
      BundleAdjust(problem, TestK(), ConvergedOptions());
  ASSERT_TRUE(result.success);
  EXPECT_LT(WeightedRms(problem, result.poses, result.points, {}), 0.55);
  EXPECT_EQ(result.poses.at(0).rotation.coeffs(),
            problem.poses.at(0).rotation.coeffs());
  const GeometryErrors errors = CompareUpToScale(
      scene, 0, result.poses, result.points, /*estimate_scale=*/true);
  EXPECT_NEAR(errors.scale, 1.0, 0.2);
  EXPECT_LT(errors.max_rotation_deg, kMaxRotationErrorDeg);
  EXPECT_LT(errors.max_center_error, 0.01);  // Of a 1 m baseline.
  // Depth noise of a point at z = 8 m over a 1 m baseline: z^2 sigma / (f b)
  // is about 6 cm.
  EXPECT_LT(errors.rms_point_error, 0.1);
}

TEST(BundleAdjust, SparseSchurMatchesDenseSchur) {
  const BaScene scene = MakeRingScene(8, 120, 6.0, 0.0, 82);
  const BundleAdjustmentProblem problem = PerturbedProblem(scene, {100}, 83);
  BundleAdjustmentOptions dense = ConvergedOptions();
  dense.max_free_poses_for_dense = 100;
  BundleAdjustmentOptions sparse = ConvergedOptions();
  sparse.max_free_poses_for_dense = 0;
  const BundleAdjustmentResult a = BundleAdjust(problem, TestK(), dense);
  const BundleAdjustmentResult b = BundleAdjust(problem, TestK(), sparse);
  ASSERT_TRUE(a.success);
  ASSERT_TRUE(b.success);
  EXPECT_EQ(a.linear_solver_used, "DENSE_SCHUR");
  EXPECT_EQ(b.linear_solver_used, "SPARSE_SCHUR");
  for (const auto& [id, pose] : a.poses) {
    EXPECT_LT((pose.translation - b.poses.at(id).translation).norm(), 1e-6);
    EXPECT_LT(RotationAngleDeg(pose.rotation, b.poses.at(id).rotation), 1e-5);
  }
  for (const auto& [id, x] : a.points) {
    EXPECT_LT((x - b.points.at(id)).norm(), 1e-6);
  }
}

TEST(BundleAdjust, IsDeterministicWhateverTheHashOrder) {
  const BaScene scene = MakeRingScene(5, 80, 6.0, 0.02, 84);
  const BundleAdjustmentProblem problem = PerturbedProblem(scene, {100}, 85);
  // The same content inserted in reverse order into maps of another size.
  BundleAdjustmentProblem shuffled;
  shuffled.poses.reserve(1000);
  shuffled.points.reserve(5000);
  std::vector<std::pair<frame_t, Rigid3d>> poses(problem.poses.begin(),
                                                 problem.poses.end());
  std::sort(poses.begin(), poses.end(),
            [](const auto& a, const auto& b) { return a.first > b.first; });
  for (const auto& [id, pose] : poses) shuffled.poses[id] = pose;
  std::vector<std::pair<point3d_t, Eigen::Vector3d>> points(
      problem.points.begin(), problem.points.end());
  std::sort(points.begin(), points.end(),
            [](const auto& a, const auto& b) { return a.first > b.first; });
  for (const auto& [id, x] : points) shuffled.points[id] = x;
  shuffled.fixed_pose_ids = problem.fixed_pose_ids;
  shuffled.observations = problem.observations;

  const BundleAdjustmentResult a = BundleAdjust(problem, TestK());
  const BundleAdjustmentResult b = BundleAdjust(shuffled, TestK());
  const BundleAdjustmentResult c = BundleAdjust(problem, TestK());
  ASSERT_TRUE(a.success);
  for (const BundleAdjustmentResult* other : {&b, &c}) {
    EXPECT_EQ(a.final_cost, other->final_cost);
    EXPECT_EQ(a.outlier_observations, other->outlier_observations);
    for (const auto& [id, pose] : a.poses) {
      EXPECT_EQ(pose.rotation.coeffs(), other->poses.at(id).rotation.coeffs());
      EXPECT_EQ(pose.translation, other->poses.at(id).translation);
    }
    for (const auto& [id, x] : a.points) EXPECT_EQ(x, other->points.at(id));
  }
}

TEST(BundleAdjust, FixedPointsRefineOnlyThePoses) {
  const BaScene scene = MakeRingScene(4, 200, 6.0, 0.0, 86);
  BundleAdjustmentProblem problem = PerturbedProblem(scene, {}, 87);
  problem.points = scene.points;  // Exact and fixed: they hold the gauge.
  for (const auto& [id, x] : scene.points) problem.fixed_point_ids.insert(id);
  const BundleAdjustmentResult result =
      BundleAdjust(problem, TestK(), ConvergedOptions());
  ASSERT_TRUE(result.success);
  for (const auto& [id, x] : scene.points) EXPECT_EQ(result.points.at(id), x);
  const GeometryErrors errors = CompareUpToScale(
      scene, 100, result.poses, result.points, /*estimate_scale=*/false);
  EXPECT_LT(errors.max_rotation_deg, kMaxRotationErrorDeg);
  EXPECT_LT(errors.max_center_error, 0.02);
}

TEST(BundleAdjust, FixedPosesRefineOnlyThePoints) {
  const BaScene scene = MakeRingScene(4, 60, 6.0, 0.0, 88);
  BundleAdjustmentProblem problem = PerturbedProblem(scene, {}, 89);
  problem.poses = scene.poses;
  for (const auto& [id, pose] : scene.poses) problem.fixed_pose_ids.insert(id);
  const BundleAdjustmentResult result =
      BundleAdjust(problem, TestK(), ConvergedOptions());
  ASSERT_TRUE(result.success);
  const GeometryErrors errors = CompareUpToScale(
      scene, 100, result.poses, result.points, /*estimate_scale=*/false);
  EXPECT_LT(errors.max_center_error, 1e-12);
  EXPECT_LT(errors.rms_point_error, 0.01);
}

TEST(BundleAdjust, PointBehindACameraIsLeftOutAndReported) {
  const BaScene scene = MakeRingScene(4, 30, 6.0, 0.0, 90);
  BundleAdjustmentProblem problem = PerturbedProblem(scene, {100}, 91);
  // A fixed point behind the fixed camera 100 (beyond its center, away from
  // the ring's middle): its observation cannot be evaluated, and must not
  // make the solver fail at the initial point.
  problem.points[5000] = 1.5 * Center(scene.poses.at(100));
  problem.fixed_point_ids.insert(5000);
  problem.observations.push_back({100, 5000, Eigen::Vector2d(320, 240), 0});
  const BundleAdjustmentResult result =
      BundleAdjust(problem, TestK(), ConvergedOptions());
  ASSERT_TRUE(result.success);
  ASSERT_EQ(result.outlier_observations.size(), 1u);
  EXPECT_EQ(result.outlier_observations[0], problem.observations.size() - 1);
  EXPECT_LT(WeightedRms(problem, result.poses, result.points,
                        {problem.observations.size() - 1}),
            0.55);
}

TEST(BundleAdjust, NothingToOptimize) {
  const BaScene scene = MakeRingScene(3, 20, 6.0, 0.0, 92);
  BundleAdjustmentProblem problem =
      PerturbedProblem(scene, {100, 101, 102}, 93);
  for (const auto& [id, x] : scene.points) problem.fixed_point_ids.insert(id);
  const BundleAdjustmentResult result = BundleAdjust(problem, TestK());
  EXPECT_FALSE(result.success);
  EXPECT_EQ(result.reason, BundleAdjustmentFailure::kNothingToOptimize);
  EXPECT_EQ(result.points.size(), problem.points.size());
}

TEST(BundleAdjust, MisuseThrows) {
  const BaScene scene = MakeRingScene(3, 20, 6.0, 0.0, 94);
  // No fixed pose: the gauge is free.
  EXPECT_THROW(BundleAdjust(PerturbedProblem(scene, {}, 95), TestK()),
               CheckError);
  // An observation of an unknown point.
  BundleAdjustmentProblem problem = PerturbedProblem(scene, {100}, 96);
  problem.observations.push_back({100, 424242, Eigen::Vector2d(1, 1), 0});
  EXPECT_THROW(BundleAdjust(problem, TestK()), CheckError);
  BundleAdjustmentOptions options;
  options.max_iterations = 0;
  EXPECT_THROW(
      BundleAdjust(PerturbedProblem(scene, {100}, 97), TestK(), options),
      CheckError);
}

}  // namespace
}  // namespace slamdb
