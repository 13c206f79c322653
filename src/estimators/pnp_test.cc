#include "estimators/pnp.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "estimators/bundle_adjustment.h"
#include "util/check.h"

namespace slamdb {
namespace {

Eigen::Matrix3d TestK() {
  Eigen::Matrix3d K;
  K << 520, 0, 320, 0, 515, 240, 0, 0, 1;
  return K;
}

Eigen::Vector3d RandomUnitVector(std::mt19937* rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  return Eigen::Vector3d(normal(*rng), normal(*rng), normal(*rng)).normalized();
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

struct PnpScene {
  Rigid3d cam_from_world;
  std::vector<Eigen::Vector2d> points2d;
  std::vector<Eigen::Vector3d> points3d;
  std::vector<char> is_outlier;
  double mean_depth = 0;
};

// Points 3-9 m in front of a random camera inside a 640x480 image, with
// `noise_px` Gaussian pixel noise. Outliers get a uniformly random pixel at
// least 20 px from their true projection.
PnpScene MakeScene(int num_points, double outlier_ratio, double noise_px,
                   uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, noise_px);
  const Eigen::Matrix3d K = TestK();
  PnpScene scene;
  scene.cam_from_world = Perturb(Rigid3d(), 90, 5.0, &rng);
  const Rigid3d world_from_cam = scene.cam_from_world.Inverse();
  for (int i = 0; i < num_points; ++i) {
    const double z = 3.0 + 6.0 * uni(rng);
    const Eigen::Vector2d uv(640 * uni(rng), 480 * uni(rng));
    const Eigen::Vector3d p_cam((uv.x() - K(0, 2)) / K(0, 0) * z,
                                (uv.y() - K(1, 2)) / K(1, 1) * z, z);
    scene.mean_depth += z / num_points;
    scene.points3d.push_back(world_from_cam * p_cam);
    const bool outlier = uni(rng) < outlier_ratio;
    Eigen::Vector2d observed = uv + Eigen::Vector2d(noise(rng), noise(rng));
    if (outlier) {
      do {
        observed = Eigen::Vector2d(640 * uni(rng), 480 * uni(rng));
      } while ((observed - uv).norm() < 20);
    }
    scene.points2d.push_back(observed);
    scene.is_outlier.push_back(outlier);
  }
  return scene;
}

TEST(EstimatePosePnpRansac, RecoversPoseWithNoiseAndOutliers) {
  for (uint32_t seed = 1; seed <= 8; ++seed) {
    const PnpScene scene = MakeScene(200, 0.3, 0.5, seed);
    const PnpResult result =
        EstimatePosePnpRansac(scene.points2d, scene.points3d, TestK());
    ASSERT_TRUE(result.success)
        << "seed " << seed << ": " << ToString(result.reason);
    EXPECT_EQ(result.reason, PnpFailure::kNone);
    EXPECT_LT(RotationAngleDeg(result.cam_from_world.rotation,
                               scene.cam_from_world.rotation),
              0.1)
        << "seed " << seed;
    EXPECT_LT(
        (Center(result.cam_from_world) - Center(scene.cam_from_world)).norm(),
        0.01 * scene.mean_depth)
        << "seed " << seed;
    ASSERT_EQ(result.inlier_mask.size(), scene.points2d.size());
    int num_true_inliers = 0;
    for (size_t i = 0; i < scene.points2d.size(); ++i) {
      num_true_inliers += !scene.is_outlier[i];
      EXPECT_EQ(result.inlier_mask[i], scene.is_outlier[i] ? 0 : 1)
          << "seed " << seed << " correspondence " << i;
    }
    EXPECT_EQ(result.num_inliers, num_true_inliers);
    EXPECT_GE(result.best_hypothesis_inliers, num_true_inliers - 2);
    EXPECT_GT(result.num_iterations, 0);
    EXPECT_LT(result.num_iterations, PnpOptions().max_iterations);
    EXPECT_FALSE(result.prior_was_best);
  }
}

TEST(EstimatePosePnpRansac, ExactDataGivesExactPose) {
  const PnpScene scene = MakeScene(50, 0.0, 0.0, 11);
  const PnpResult result =
      EstimatePosePnpRansac(scene.points2d, scene.points3d, TestK());
  ASSERT_TRUE(result.success);
  EXPECT_LT(RotationAngleDeg(result.cam_from_world.rotation,
                             scene.cam_from_world.rotation),
            1e-6);
  EXPECT_LT(
      (result.cam_from_world.translation - scene.cam_from_world.translation)
          .norm(),
      1e-6);
  EXPECT_EQ(result.num_inliers, 50);
}

TEST(EstimatePosePnpRansac, FailsWithTooFewCorrespondences) {
  const PnpScene scene = MakeScene(10, 0.0, 0.5, 12);
  PnpOptions options;
  options.min_inliers = 15;
  const PnpResult result =
      EstimatePosePnpRansac(scene.points2d, scene.points3d, TestK(), options);
  EXPECT_FALSE(result.success);
  EXPECT_EQ(result.reason, PnpFailure::kTooFewCorrespondences);
  EXPECT_EQ(result.num_inliers, 0);
  EXPECT_EQ(result.inlier_mask, std::vector<char>(10, 0));
  EXPECT_EQ(result.cam_from_world.translation, Eigen::Vector3d::Zero());
  EXPECT_EQ(result.cam_from_world.rotation.coeffs(),
            Eigen::Quaterniond::Identity().coeffs());
}

TEST(EstimatePosePnpRansac, FailsWithFewerInliersThanTheMinimum) {
  // 12 good correspondences among 60; 15 are required.
  PnpScene scene = MakeScene(60, 0.0, 0.5, 13);
  std::mt19937 rng(14);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (size_t i = 12; i < scene.points2d.size(); ++i) {
    scene.points2d[i] = Eigen::Vector2d(640 * uni(rng), 480 * uni(rng));
  }
  PnpOptions options;
  options.min_inliers = 15;
  const PnpResult result =
      EstimatePosePnpRansac(scene.points2d, scene.points3d, TestK(), options);
  EXPECT_FALSE(result.success);
  EXPECT_EQ(result.reason, PnpFailure::kTooFewInliers);
  EXPECT_EQ(result.num_inliers, 0);
  EXPECT_EQ(result.inlier_mask, std::vector<char>(60, 0));
  EXPECT_EQ(result.cam_from_world.translation, Eigen::Vector3d::Zero());
  EXPECT_GE(result.best_hypothesis_inliers, 3);
  EXPECT_LT(result.best_hypothesis_inliers, 15);
  EXPECT_EQ(result.num_iterations, options.max_iterations);

  // The same data passes when 10 inliers are enough.
  options.min_inliers = 10;
  const PnpResult relaxed =
      EstimatePosePnpRansac(scene.points2d, scene.points3d, TestK(), options);
  ASSERT_TRUE(relaxed.success);
  EXPECT_EQ(relaxed.num_inliers, 12);
  EXPECT_LT(RotationAngleDeg(relaxed.cam_from_world.rotation,
                             scene.cam_from_world.rotation),
            0.5);
}

TEST(EstimatePosePnpRansac, CollinearPointsGiveNoHypothesis) {
  std::vector<Eigen::Vector3d> points3d;
  std::vector<Eigen::Vector2d> points2d;
  const Rigid3d pose;
  for (int i = 0; i < 30; ++i) {
    const Eigen::Vector3d x(0.1 * i - 1.5, 0.05 * i - 0.75, 5.0 + 0.1 * i);
    points3d.push_back(x);
    double depth = 0;
    points2d.push_back(ProjectToPixel(TestK(), pose, x, &depth));
  }
  const PnpResult result = EstimatePosePnpRansac(points2d, points3d, TestK());
  EXPECT_FALSE(result.success);
  EXPECT_EQ(result.reason, PnpFailure::kNoHypothesis);
}

TEST(EstimatePosePnpRansac, PriorPoseIsAHypothesis) {
  // 80% outliers and only 5 samples: plain RANSAC is very unlikely to draw an
  // all-inlier sample, the rough prior pose carries the estimate.
  const PnpScene scene = MakeScene(200, 0.8, 0.5, 15);
  PnpOptions options;
  options.max_iterations = 5;
  const PnpResult without =
      EstimatePosePnpRansac(scene.points2d, scene.points3d, TestK(), options);
  EXPECT_FALSE(without.success);

  std::mt19937 rng(16);
  const Rigid3d prior = Perturb(scene.cam_from_world, 0.2, 0.01, &rng);
  const PnpResult with = EstimatePosePnpRansac(scene.points2d, scene.points3d,
                                               TestK(), options, prior);
  ASSERT_TRUE(with.success) << ToString(with.reason);
  EXPECT_TRUE(with.prior_was_best);
  EXPECT_LT(RotationAngleDeg(with.cam_from_world.rotation,
                             scene.cam_from_world.rotation),
            0.1);
  EXPECT_LT((Center(with.cam_from_world) - Center(scene.cam_from_world)).norm(),
            0.01 * scene.mean_depth);
  for (size_t i = 0; i < scene.points2d.size(); ++i) {
    EXPECT_EQ(with.inlier_mask[i], scene.is_outlier[i] ? 0 : 1) << i;
  }
}

TEST(EstimatePosePnpRansac, WrongPriorDoesNotHurt) {
  const PnpScene scene = MakeScene(150, 0.3, 0.5, 17);
  std::mt19937 rng(18);
  const Rigid3d wrong_prior = Perturb(scene.cam_from_world, 40, 2.0, &rng);
  const PnpResult result = EstimatePosePnpRansac(
      scene.points2d, scene.points3d, TestK(), PnpOptions(), wrong_prior);
  ASSERT_TRUE(result.success);
  EXPECT_FALSE(result.prior_was_best);
  EXPECT_LT(RotationAngleDeg(result.cam_from_world.rotation,
                             scene.cam_from_world.rotation),
            0.1);
}

TEST(EstimatePosePnpRansac, IsDeterministic) {
  const PnpScene scene = MakeScene(150, 0.4, 0.5, 19);
  const PnpResult a =
      EstimatePosePnpRansac(scene.points2d, scene.points3d, TestK());
  const PnpResult b =
      EstimatePosePnpRansac(scene.points2d, scene.points3d, TestK());
  ASSERT_TRUE(a.success);
  EXPECT_EQ(a.cam_from_world.rotation.coeffs(),
            b.cam_from_world.rotation.coeffs());
  EXPECT_EQ(a.cam_from_world.translation, b.cam_from_world.translation);
  EXPECT_EQ(a.inlier_mask, b.inlier_mask);
  EXPECT_EQ(a.num_iterations, b.num_iterations);

  // Another seed samples differently and still finds the pose.
  PnpOptions options;
  options.random_seed = 7;
  const PnpResult c =
      EstimatePosePnpRansac(scene.points2d, scene.points3d, TestK(), options);
  ASSERT_TRUE(c.success);
  EXPECT_EQ(c.inlier_mask, a.inlier_mask);
  EXPECT_LT(RotationAngleDeg(c.cam_from_world.rotation,
                             scene.cam_from_world.rotation),
            0.1);
}

TEST(EstimatePosePnpRansac, WithoutRefinementStillFindsThePose) {
  const PnpScene scene = MakeScene(150, 0.3, 0.5, 20);
  PnpOptions options;
  options.refine = false;
  const PnpResult result =
      EstimatePosePnpRansac(scene.points2d, scene.points3d, TestK(), options);
  ASSERT_TRUE(result.success);
  // A minimal-sample pose: coarser than the refined one.
  EXPECT_LT(RotationAngleDeg(result.cam_from_world.rotation,
                             scene.cam_from_world.rotation),
            1.0);
}

TEST(EstimatePosePnpRansac, MisuseThrows) {
  const PnpScene scene = MakeScene(20, 0.0, 0.5, 21);
  std::vector<Eigen::Vector2d> short2d(scene.points2d.begin(),
                                       scene.points2d.end() - 1);
  EXPECT_THROW(EstimatePosePnpRansac(short2d, scene.points3d, TestK()),
               CheckError);
  PnpOptions options;
  options.confidence = 0.0;
  EXPECT_THROW(
      EstimatePosePnpRansac(scene.points2d, scene.points3d, TestK(), options),
      CheckError);
}

}  // namespace
}  // namespace slamdb
