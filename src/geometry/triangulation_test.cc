#include "geometry/triangulation.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "util/check.h"

namespace slamdb {
namespace {

// A camera at `center` looking at `target` (z forward, y roughly down).
Rigid3d LookAt(const Eigen::Vector3d& center, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - center).normalized();
  Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z);
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d world_from_cam;
  world_from_cam << x, y, z;
  const Eigen::Matrix3d R = world_from_cam.transpose();
  return Rigid3d(Eigen::Quaterniond(R), -R * center);
}

Eigen::Vector2d Project(const Rigid3d& cam_from_world, const Eigen::Vector3d& X) {
  return (cam_from_world * X).hnormalized();
}

// Cameras on a ring of radius 4 around the origin, all looking at it.
std::vector<Rigid3d> CameraRing(int num_cameras, double arc_deg) {
  std::vector<Rigid3d> cams;
  for (int i = 0; i < num_cameras; ++i) {
    const double a = (arc_deg * M_PI / 180.0) * i / std::max(1, num_cameras - 1);
    const Eigen::Vector3d center(4 * std::sin(a), 0.3 * i, -4 * std::cos(a));
    cams.push_back(LookAt(center, Eigen::Vector3d::Zero()));
  }
  return cams;
}

TEST(Triangulation, TwoViewExactPointsRecovered) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> box(-1.0, 1.0);
  const std::vector<Rigid3d> cams = CameraRing(2, 30.0);
  for (int k = 0; k < 100; ++k) {
    const Eigen::Vector3d X(box(rng), box(rng), box(rng));
    const std::optional<Eigen::Vector3d> Y =
        TriangulatePoint(cams[0], cams[1], Project(cams[0], X), Project(cams[1], X));
    ASSERT_TRUE(Y.has_value());
    EXPECT_LT((*Y - X).norm(), 1e-9);
  }
}

TEST(Triangulation, MultiViewExactAndNoisyPoints) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> box(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.5 / 500.0);  // 0.5 px at f=500.
  const std::vector<Rigid3d> cams = CameraRing(5, 60.0);
  double noisy_error_sum = 0.0;
  for (int k = 0; k < 100; ++k) {
    const Eigen::Vector3d X(box(rng), box(rng), box(rng));
    std::vector<Eigen::Vector2d> exact, noisy;
    for (const Rigid3d& cam : cams) {
      exact.push_back(Project(cam, X));
      noisy.push_back(exact.back() + Eigen::Vector2d(noise(rng), noise(rng)));
    }
    const std::optional<Eigen::Vector3d> Y = TriangulateMultiViewPoint(cams, exact);
    ASSERT_TRUE(Y.has_value());
    EXPECT_LT((*Y - X).norm(), 1e-9);
    const std::optional<Eigen::Vector3d> Z = TriangulateMultiViewPoint(cams, noisy);
    ASSERT_TRUE(Z.has_value());
    noisy_error_sum += (*Z - X).norm();
  }
  // 0.5 px of noise over five views 4 m away: millimetres, not centimetres.
  EXPECT_LT(noisy_error_sum / 100, 0.01);
}

TEST(Triangulation, MultiViewNeedsTwoViewsAndMatchingSizes) {
  const std::vector<Rigid3d> cams = CameraRing(2, 30.0);
  EXPECT_FALSE(TriangulateMultiViewPoint({cams[0]}, {Eigen::Vector2d(0, 0)}));
  EXPECT_THROW(TriangulateMultiViewPoint(cams, {Eigen::Vector2d(0, 0)}),
               CheckError);
}

TEST(Triangulation, ParallelRaysAreAtInfinity) {
  // Same direction seen from two centers 1 m apart: the rays meet at infinity.
  const Rigid3d cam1;
  const Rigid3d cam2(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-1, 0, 0));
  const Eigen::Vector2d x(0.1, -0.2);
  EXPECT_FALSE(TriangulatePoint(cam1, cam2, x, x).has_value());
  EXPECT_FALSE(TriangulateMultiViewPoint({cam1, cam2}, {x, x}).has_value());
}

TEST(Triangulation, IdenticalViewsAreRejectedWhenChecked) {
  // The same ray twice: the DLT is rank-deficient and its answer meaningless;
  // the checked variant rejects it (zero parallax).
  const Rigid3d cam(Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX())),
                    Eigen::Vector3d(0.1, 0.2, 0.3));
  const Eigen::Vector2d x(0.1, -0.2);
  const Eigen::Vector2d focal(500, 500);
  TriangulationOptions options;
  options.min_parallax_deg = 1e-9;
  EXPECT_FALSE(TriangulatePointChecked(cam, cam, x, x, focal, focal, options));
}

TEST(Triangulation, ParallaxAngle) {
  EXPECT_NEAR(ParallaxAngleDeg(Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(1, 0, 0),
                               Eigen::Vector3d(0, 0, 1)),
              90.0, 1e-12);
  EXPECT_NEAR(ParallaxAngleDeg(Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(1, 0, 0),
                               Eigen::Vector3d(0, 0, std::sqrt(3.0))),
              60.0, 1e-12);
  // Small angles stay accurate: baseline 1 mm at 10 m is 1e-4 rad.
  EXPECT_NEAR(ParallaxAngleDeg(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1e-3, 0, 0),
                               Eigen::Vector3d(0, 0, 10)),
              1e-4 * 180.0 / M_PI, 1e-9);
  // Pose overload: centers are -R^T t.
  const Rigid3d cam1(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1, 0, 0));
  const Rigid3d cam2(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-1, 0, 0));
  EXPECT_NEAR(ParallaxAngleDeg(cam1, cam2, Eigen::Vector3d(0, 0, 1)), 90.0, 1e-12);
}

TEST(Triangulation, ReprojectionErrorInPixels) {
  const Rigid3d cam;
  const Eigen::Vector3d X(0.2, 0.1, 2.0);  // Projects to (0.1, 0.05).
  const Eigen::Vector2d focal(500, 400);
  EXPECT_NEAR(SquaredReprojectionErrorPx(cam, X, Eigen::Vector2d(0.1, 0.05), focal),
              0.0, 1e-18);
  // 3/500 and 4/400 normalized = 3 and 4 px.
  EXPECT_NEAR(SquaredReprojectionErrorPx(
                  cam, X, Eigen::Vector2d(0.1 + 3.0 / 500, 0.05 + 4.0 / 400), focal),
              25.0, 1e-9);
  EXPECT_TRUE(std::isinf(SquaredReprojectionErrorPx(
      cam, Eigen::Vector3d(1, 1, 0), Eigen::Vector2d(0, 0), focal)));
}

class TriangulateCheckedTest : public ::testing::Test {
 protected:
  const Eigen::Vector2d focal_{500, 500};
  // Two cameras 0.5 m apart along x, both looking down +z.
  const Rigid3d cam1_;
  const Rigid3d cam2_{Eigen::Quaterniond::Identity(), Eigen::Vector3d(-0.5, 0, 0)};
};

TEST_F(TriangulateCheckedTest, AcceptsGoodPoint) {
  const Eigen::Vector3d X(0.3, -0.2, 4.0);
  const std::optional<Eigen::Vector3d> Y = TriangulatePointChecked(
      cam1_, cam2_, Project(cam1_, X), Project(cam2_, X), focal_, focal_);
  ASSERT_TRUE(Y.has_value());
  EXPECT_LT((*Y - X).norm(), 1e-9);
}

TEST_F(TriangulateCheckedTest, RejectsPointBehindCameras) {
  // A point behind both cameras projects to valid-looking image points.
  const Eigen::Vector3d X(0.3, -0.2, -4.0);
  const Eigen::Vector2d x1 = Project(cam1_, X), x2 = Project(cam2_, X);
  const std::optional<Eigen::Vector3d> Y = TriangulatePoint(cam1_, cam2_, x1, x2);
  ASSERT_TRUE(Y.has_value());  // The unchecked DLT finds it...
  EXPECT_LT((*Y - X).norm(), 1e-9);
  EXPECT_FALSE(TriangulatePointChecked(cam1_, cam2_, x1, x2, focal_, focal_));

  // ...and so does a point in front of one camera but behind the other.
  const Rigid3d cam3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, -6));
  const Eigen::Vector3d Z(0.3, -0.2, 4.0);
  EXPECT_GT(DepthInCamera(cam1_, Z), 0);
  EXPECT_LT(DepthInCamera(cam3, Z), 0);
  EXPECT_FALSE(TriangulatePointChecked(cam1_, cam3, Project(cam1_, Z),
                                       Project(cam3, Z), focal_, focal_));
}

TEST_F(TriangulateCheckedTest, RejectsLowParallax) {
  // 0.5 m baseline at 60 m: about 0.48 degrees.
  const Eigen::Vector3d X(0.0, 0.0, 60.0);
  const Eigen::Vector2d x1 = Project(cam1_, X), x2 = Project(cam2_, X);
  EXPECT_NEAR(ParallaxAngleDeg(cam1_, cam2_, X), 0.477, 0.01);
  EXPECT_FALSE(TriangulatePointChecked(cam1_, cam2_, x1, x2, focal_, focal_));
  TriangulationOptions options;
  options.min_parallax_deg = 0.4;
  EXPECT_TRUE(TriangulatePointChecked(cam1_, cam2_, x1, x2, focal_, focal_, options));
}

TEST_F(TriangulateCheckedTest, RejectsLargeReprojectionError) {
  const Eigen::Vector3d X(0.3, -0.2, 4.0);
  // 10 px off the epipolar line (vertical, the baseline being horizontal).
  const Eigen::Vector2d x2 = Project(cam2_, X) + Eigen::Vector2d(0, 10.0 / 500);
  EXPECT_FALSE(TriangulatePointChecked(cam1_, cam2_, Project(cam1_, X), x2,
                                       focal_, focal_));
  TriangulationOptions options;
  options.max_reproj_error_px = 6.0;  // Split over two views: ~5 px each.
  EXPECT_TRUE(TriangulatePointChecked(cam1_, cam2_, Project(cam1_, X), x2, focal_,
                                      focal_, options));
}

TEST_F(TriangulateCheckedTest, InvalidOptionsThrow) {
  TriangulationOptions options;
  options.max_reproj_error_px = 0;
  EXPECT_FALSE(options.Check());
  EXPECT_THROW(TriangulatePointChecked(cam1_, cam2_, Eigen::Vector2d(0, 0),
                                       Eigen::Vector2d(0, 0), focal_, focal_, options),
               CheckError);
}

}  // namespace
}  // namespace slamdb
