#include "estimators/sim3.h"

#include <gtest/gtest.h>

#include <random>

namespace slamdb {
namespace {

Eigen::Matrix3d TestK() {
  Eigen::Matrix3d K;
  K << 500, 0, 320, 0, 500, 240, 0, 0, 1;
  return K;
}

Eigen::Vector2d Project(const Eigen::Vector3d& x) {
  const Eigen::Vector3d p = TestK() * x;
  return p.head<2>() / p.z();
}

Sim3d TrueSim3() {
  Sim3d s;
  s.scale = 0.45;
  s.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d(0.3, 1, 0.1).normalized()));
  s.translation = Eigen::Vector3d(0.4, -0.1, 0.3);
  return s;
}

// `n` points seen by both cameras, `outliers` of them with point1 replaced
// by a random point; pixel noise of 0.7 px.
std::vector<Sim3Correspondence> MakeData(int n, int outliers, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(-2, 2), uz(4, 10);
  std::normal_distribution<double> noise(0, 0.7);
  const Sim3d s = TrueSim3();
  std::vector<Sim3Correspondence> data;
  while (static_cast<int>(data.size()) < n) {
    Sim3Correspondence c;
    c.point2 = Eigen::Vector3d(ux(rng), ux(rng) * 0.7, uz(rng));
    c.point1 = s * c.point2;
    if (c.point1.z() <= 0.5) continue;
    c.pixel1 = Project(c.point1) + Eigen::Vector2d(noise(rng), noise(rng));
    c.pixel2 = Project(c.point2) + Eigen::Vector2d(noise(rng), noise(rng));
    data.push_back(c);
  }
  for (int i = 0; i < outliers; ++i) {
    data[i].point1 = Eigen::Vector3d(ux(rng), ux(rng), uz(rng) * 0.45);
  }
  return data;
}

TEST(Sim3Test, RecoversTheSimilarityDespiteOutliers) {
  const std::vector<Sim3Correspondence> data = MakeData(120, 40, 1);
  const Sim3Result result = EstimateSim3(data, TestK(), Sim3Options());
  ASSERT_TRUE(result.success);
  const Sim3d truth = TrueSim3();
  EXPECT_NEAR(result.cam1_from_cam2.scale, truth.scale, 0.01 * truth.scale);
  EXPECT_LT(RotationAngleDeg(result.cam1_from_cam2.rotation, truth.rotation), 0.3);
  EXPECT_LT((result.cam1_from_cam2.translation - truth.translation).norm(), 0.02);
  int outliers_in = 0, inliers_in = 0;
  for (int i = 0; i < 120; ++i) (i < 40 ? outliers_in : inliers_in) += result.inlier_mask[i];
  EXPECT_LE(outliers_in, 2);
  EXPECT_GE(inliers_in, 76);
  EXPECT_EQ(result.num_inliers, outliers_in + inliers_in);
}

TEST(Sim3Test, FailsWithTooFewOrNoConsistentMatches) {
  EXPECT_FALSE(EstimateSim3(MakeData(15, 0, 2), TestK(), Sim3Options()).success);
  // Every correspondence an outlier.
  EXPECT_FALSE(EstimateSim3(MakeData(60, 60, 3), TestK(), Sim3Options()).success);
}

TEST(Sim3Test, IsDeterministic) {
  const std::vector<Sim3Correspondence> data = MakeData(80, 30, 4);
  const Sim3Result a = EstimateSim3(data, TestK(), Sim3Options());
  const Sim3Result b = EstimateSim3(data, TestK(), Sim3Options());
  ASSERT_TRUE(a.success);
  EXPECT_EQ(a.inlier_mask, b.inlier_mask);
  EXPECT_EQ(a.cam1_from_cam2.scale, b.cam1_from_cam2.scale);
}

// Monocular map points: depths off by a few percent (along the viewing ray,
// so the pixels stay right). The 3-D fit takes the scale from the depths;
// the reprojection refinement from the pixels.
TEST(Sim3Test, ReprojectionRefinementRecoversTheScaleFromNoisyDepths) {
  std::vector<Sim3Correspondence> data = MakeData(150, 0, 5);
  std::mt19937 rng(6);
  std::normal_distribution<double> depth_noise(0, 0.06);
  for (Sim3Correspondence& c : data) {
    c.point1 *= 1 + depth_noise(rng);
    c.point2 *= 1 + depth_noise(rng);
  }
  Sim3Options fit_only;
  fit_only.reprojection_iterations = 0;
  fit_only.inlier_chi2 = 1e6;  // The depth noise must not decide the inliers.
  Sim3Options refined = fit_only;
  refined.reprojection_iterations = 10;
  const Sim3Result a = EstimateSim3(data, TestK(), fit_only);
  const Sim3Result b = EstimateSim3(data, TestK(), refined);
  ASSERT_TRUE(a.success);
  ASSERT_TRUE(b.success);
  const double truth = TrueSim3().scale;
  const double error_fit = std::abs(a.cam1_from_cam2.scale / truth - 1);
  const double error_refined = std::abs(b.cam1_from_cam2.scale / truth - 1);
  // Measured: 6.2% from the fit, 1.1% refined.
  EXPECT_LT(error_refined, error_fit / 3) << error_fit << " " << error_refined;
  EXPECT_LT(error_refined, 0.02) << error_fit << " " << error_refined;
}

}  // namespace
}  // namespace slamdb

namespace slamdb {
namespace {

// World points seen from view 0 (x_0 = TrueSim3() * x_world) and from two
// views beside it, 0.7 px of noise, `outliers` pixels moved far.
std::vector<Sim3ViewObservation> MakeViewData(const std::vector<Rigid3d>& views, int outliers,
                                              uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(-4, 4), uz(8, 20), far(-80, 80);
  std::normal_distribution<double> noise(0, 0.7);
  const Sim3d s = TrueSim3();
  std::vector<Sim3ViewObservation> data;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d world(ux(rng), ux(rng) * 0.7, uz(rng));
    for (size_t v = 0; v < views.size(); ++v) {
      const Eigen::Vector3d x = views[v] * (s * world);
      if (x.z() <= 0.5) continue;
      data.push_back({world, static_cast<int>(v), Project(x) + Eigen::Vector2d(noise(rng), noise(rng)), 1.0});
    }
  }
  for (int i = 0; i < outliers; ++i) data[3 * i].pixel += Eigen::Vector2d(far(rng), far(rng));
  return data;
}

std::vector<Rigid3d> ThreeViews() {
  return {Rigid3d(), Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-0.3, 0, 0)),
          Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY())),
                  Eigen::Vector3d(0.25, 0.05, -0.1))};
}

TEST(Sim3InViewsTest, TheViewsBaselinesGiveTheScaleDespiteOutliers) {
  const std::vector<Rigid3d> views = ThreeViews();
  Sim3d off;
  off.scale = 1.3;
  off.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitX()));
  off.translation = Eigen::Vector3d(0.05, 0.02, -0.1);
  const Sim3d refined = RefineSim3InViews(MakeViewData(views, 40, 3), views, TestK(), 5.991, 20,
                                          off * TrueSim3());
  EXPECT_NEAR(refined.scale / TrueSim3().scale, 1.0, 0.01);
  EXPECT_LT(RotationAngleDeg(refined.rotation, TrueSim3().rotation), 0.05);
  EXPECT_LT((refined.translation - TrueSim3().translation).norm(), 0.01);
}

TEST(Sim3InViewsTest, OneViewKeepsTheScale) {
  // Scaling x_0 projects the same in view 0: only the pose can be refined.
  const std::vector<Rigid3d> one{Rigid3d()};
  Sim3d about_camera;
  about_camera.scale = 1.3;
  const Sim3d initial = about_camera * TrueSim3();
  const Sim3d refined =
      RefineSim3InViews(MakeViewData(one, 0, 4), one, TestK(), 5.991, 20, initial);
  EXPECT_DOUBLE_EQ(refined.scale, initial.scale);
  EXPECT_LT(RotationAngleDeg(refined.rotation, initial.rotation), 0.05);
  EXPECT_LT((refined.translation - initial.translation).norm(), 0.02);
}

}  // namespace
}  // namespace slamdb
