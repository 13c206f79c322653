#include "estimators/intrinsics_refinement.h"

#include <cmath>
#include <map>
#include <vector>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "util/check.h"

namespace slamdb {
namespace {

Camera TrueCamera() {
  Camera c;
  c.width = 640;
  c.height = 480;
  c.fx = 500;
  c.fy = 505;
  c.cx = 320;
  c.cy = 240;
  c.k1 = -0.12;
  c.k2 = 0.03;
  c.p1 = 0.001;
  c.p2 = -0.0005;
  return c;
}

// A car-like drive: 20 poses on an arc of radius 20 m turning 60 degrees,
// each looking along the tangent (camera z) with y down; points spread on
// both sides of the road, 4 to 40 m ahead. Observations are the true
// projections (image pixels, with distortion) plus Gaussian noise.
struct Scene {
  IntrinsicsRefinementProblem truth;
  IntrinsicsRefinementProblem noisy;  // Perturbed poses and points.
};

// `bob`: the camera also moves up and down by up to 1 m and pitches by up
// to 6 degrees; without it the motion is planar with turns about the plane's
// normal only, which leaves the aspect ratio undetermined.
Scene MakeScene(const Camera& camera, double pixel_noise, bool perturb,
                bool bob = false) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  Scene s;
  const double radius = 20, turn = 60 * M_PI / 180;
  for (int i = 0; i < 20; ++i) {
    const double a = turn * i / 19.0;
    // World: x, z on the ground plane, y down.
    const double height = bob ? std::sin(1.3 * i) : 0.0;
    const double pitch = bob ? 0.1 * std::cos(0.9 * i) : 0.0;
    const Eigen::Vector3d center(radius * (1 - std::cos(a)), height, radius * std::sin(a));
    const Eigen::Matrix3d world_from_cam =
        (Eigen::AngleAxisd(-a, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
    const Eigen::Matrix3d R = world_from_cam.transpose();
    s.truth.poses[i] = Rigid3d(Eigen::Quaterniond(R), -(R * center));
  }
  for (int j = 0; j < 1500; ++j) {
    const double a = turn * uniform(rng) * 1.2;
    const double r = radius + (uniform(rng) < 0.5 ? -1 : 1) * (3 + 15 * uniform(rng));
    const Eigen::Vector3d x(radius - r * std::cos(a), -3 + 6 * uniform(rng), r * std::sin(a) + 8);
    s.truth.points[j] = x;
  }
  for (const auto& [pid, x] : s.truth.points) {
    for (int i = 0; i < 20; ++i) {
      const Eigen::Vector3d p = s.truth.poses.at(i) * x;
      if (p.z() < 1) continue;
      const Eigen::Vector2d uv = camera.NormalizedToImage(p.hnormalized());
      if (uv.x() < 0 || uv.y() < 0 || uv.x() > camera.width || uv.y() > camera.height) continue;
      IntrinsicsObservation o;
      o.pose_id = i;
      o.point_id = pid;
      o.image_uv = uv + pixel_noise * Eigen::Vector2d(normal(rng), normal(rng));
      s.truth.observations.push_back(o);
    }
  }
  // Only points seen twice or more (RefineIntrinsics leaves out the others).
  std::map<point3d_t, int> views;
  for (const IntrinsicsObservation& o : s.truth.observations) ++views[o.point_id];
  std::vector<IntrinsicsObservation> kept;
  for (const IntrinsicsObservation& o : s.truth.observations) {
    if (views[o.point_id] >= 2) kept.push_back(o);
  }
  s.truth.observations = kept;
  s.noisy = s.truth;
  if (perturb) {
    for (auto& [id, pose] : s.noisy.poses) {
      if (id == 0) continue;
      const Eigen::Vector3d axis(normal(rng), normal(rng), normal(rng));
      pose = Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(0.003, axis.normalized())) *
                         pose.rotation,
                     pose.translation + 0.02 * Eigen::Vector3d(normal(rng), normal(rng),
                                                               normal(rng)));
    }
    for (auto& [id, x] : s.noisy.points) {
      x += 0.05 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    }
  }
  return s;
}

TEST(IntrinsicsRefinementTest, RecoversIntrinsicsFromAWrongStart) {
  // Focal length 4% and principal point 10 px off; the aspect ratio is the
  // true one and stays (the default).
  const Camera truth = TrueCamera();
  const Scene s = MakeScene(truth, 0.5, /*perturb=*/true);
  ASSERT_GT(s.truth.observations.size(), 5000u);
  Camera start = truth;
  start.fx = 480;
  start.fy = 480 * truth.fy / truth.fx;
  start.cx = 310;
  start.cy = 250;
  const IntrinsicsRefinementResult r = RefineIntrinsics(s.noisy, start);
  ASSERT_TRUE(r.success) << r.failure;
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.camera.fx, truth.fx, 0.005 * truth.fx);
  EXPECT_NEAR(r.camera.fy / r.camera.fx, truth.fy / truth.fx, 1e-12);
  EXPECT_NEAR(r.camera.cx, truth.cx, 1.0);
  EXPECT_NEAR(r.camera.cy, truth.cy, 1.0);
  // Distortion and size are the input's.
  EXPECT_EQ(r.camera.k1, start.k1);
  EXPECT_EQ(r.camera.p2, start.p2);
  EXPECT_EQ(r.camera.width, start.width);
  // The wrong start reprojects worse than the refined camera, which reaches
  // the noise level (0.5 px per axis: 0.71 px rms).
  EXPECT_GT(r.initial_rms_px, 2.0);
  EXPECT_LT(r.final_rms_px, 0.8);
  EXPECT_EQ(r.num_observations, static_cast<int>(s.noisy.observations.size()));
  EXPECT_GT(r.num_inliers, 0.95 * r.num_observations);
  // The standard deviations cover the errors; the held aspect ratio adds
  // nothing of its own to fy's.
  ASSERT_TRUE(r.has_sigmas);
  EXPECT_GT(r.fx_sigma, 0.0);
  EXPECT_LT(std::abs(r.camera.fx - truth.fx), 5 * r.fx_sigma);
  EXPECT_LT(std::abs(r.camera.cx - truth.cx), 5 * r.cx_sigma);
  EXPECT_LT(std::abs(r.camera.cy - truth.cy), 5 * r.cy_sigma);
  EXPECT_NEAR(r.fy_sigma, r.fx_sigma * truth.fy / truth.fx, 1e-9);
}

TEST(IntrinsicsRefinementTest, RefinesRadialDistortionWhenAsked) {
  // Started with no radial distortion (k1 -0.12, k2 0.03 true) and the focal
  // length 4% off: with k1, k2 free both come back; held, the focal length
  // absorbs what it can and the reprojection stays above the noise.
  const Camera truth = TrueCamera();
  const Scene s = MakeScene(truth, 0.5, /*perturb=*/true);
  Camera start = truth;
  start.fx = 480;
  start.fy = 480 * truth.fy / truth.fx;
  start.k1 = 0;
  start.k2 = 0;
  IntrinsicsRefinementOptions options;
  options.refine_radial_distortion = true;
  const IntrinsicsRefinementResult r = RefineIntrinsics(s.noisy, start, options);
  ASSERT_TRUE(r.success) << r.failure;
  EXPECT_NEAR(r.camera.fx, truth.fx, 0.005 * truth.fx);
  EXPECT_NEAR(r.camera.k1, truth.k1, 0.01);
  EXPECT_NEAR(r.camera.k2, truth.k2, 0.02);
  EXPECT_LT(r.final_rms_px, 0.8);
  // Tangential terms are not refined.
  EXPECT_EQ(r.camera.p1, start.p1);
  EXPECT_EQ(r.camera.p2, start.p2);
  ASSERT_TRUE(r.has_sigmas);
  EXPECT_GT(r.k1_sigma, 0.0);
  EXPECT_LT(std::abs(r.camera.k1 - truth.k1), 5 * r.k1_sigma);
  EXPECT_LT(std::abs(r.camera.k2 - truth.k2), 5 * r.k2_sigma);

  options.refine_radial_distortion = false;
  const IntrinsicsRefinementResult held = RefineIntrinsics(s.noisy, start, options);
  ASSERT_TRUE(held.success) << held.failure;
  EXPECT_EQ(held.camera.k1, 0.0);
  EXPECT_EQ(held.camera.k2, 0.0);
  EXPECT_EQ(held.k1_sigma, 0.0);
  // Measured: 0.92 px against 0.66 px, fx 2.3 px off against 0.2 px.
  EXPECT_GT(held.final_rms_px, 1.2 * r.final_rms_px);
  EXPECT_GT(std::abs(held.camera.fx - truth.fx), 4 * std::abs(r.camera.fx - truth.fx));
}

TEST(IntrinsicsRefinementTest, RefinesFisheyeRadialTermsWhenAsked) {
  Camera truth = TrueCamera();
  truth.model = CameraModel::kKannalaBrandt;
  truth.p1 = truth.p2 = 0;
  truth.k1 = 0.02;
  truth.k2 = -0.005;
  truth.k3 = 0.001;
  truth.k4 = 0;
  const Scene s = MakeScene(truth, 0.5, /*perturb=*/true);
  Camera start = truth;
  start.k1 = 0;
  start.k2 = 0;
  IntrinsicsRefinementOptions options;
  options.refine_radial_distortion = true;
  const IntrinsicsRefinementResult r = RefineIntrinsics(s.noisy, start, options);
  ASSERT_TRUE(r.success) << r.failure;
  EXPECT_NEAR(r.camera.k1, truth.k1, 0.005);
  EXPECT_NEAR(r.camera.fx, truth.fx, 0.005 * truth.fx);
  EXPECT_EQ(r.camera.k3, truth.k3);
  EXPECT_LT(r.final_rms_px, 0.8);
}

TEST(IntrinsicsRefinementTest, RefinesTheAspectRatioWhenAskedAndDetermined) {
  const Camera truth = TrueCamera();
  const Scene s = MakeScene(truth, 0.5, /*perturb=*/true, /*bob=*/true);
  Camera start = truth;
  start.fx = 480;
  start.fy = 480;  // Aspect 1 instead of 1.01.
  IntrinsicsRefinementOptions options;
  options.refine_aspect_ratio = true;
  const IntrinsicsRefinementResult r = RefineIntrinsics(s.noisy, start, options);
  ASSERT_TRUE(r.success) << r.failure;
  EXPECT_NEAR(r.camera.fx, truth.fx, 0.005 * truth.fx);
  EXPECT_NEAR(r.camera.fy, truth.fy, 0.005 * truth.fy);
  EXPECT_LT(r.final_rms_px, 0.8);

  // Kept: fy follows fx at the given ratio, and the principal point stays
  // when asked to.
  options.refine_aspect_ratio = false;
  options.refine_principal_point = false;
  const IntrinsicsRefinementResult kept = RefineIntrinsics(s.noisy, start, options);
  ASSERT_TRUE(kept.success) << kept.failure;
  EXPECT_EQ(kept.camera.fy, kept.camera.fx);
  EXPECT_EQ(kept.camera.cx, start.cx);
  EXPECT_EQ(kept.camera.cy, start.cy);
}

TEST(IntrinsicsRefinementTest, ExactInputStaysPut) {
  // Noise-free projections by Camera::NormalizedToImage: the functor's
  // distortion is the camera's, so the true parameters are the minimum.
  const Camera truth = TrueCamera();
  const Scene s = MakeScene(truth, 0.0, /*perturb=*/false);
  const IntrinsicsRefinementResult r = RefineIntrinsics(s.truth, truth);
  ASSERT_TRUE(r.success) << r.failure;
  EXPECT_NEAR(r.camera.fx, truth.fx, 1e-6);
  EXPECT_NEAR(r.camera.fy, truth.fy, 1e-6);
  EXPECT_NEAR(r.camera.cx, truth.cx, 1e-6);
  EXPECT_NEAR(r.camera.cy, truth.cy, 1e-6);
  EXPECT_LT(r.initial_rms_px, 1e-6);
  EXPECT_LT(r.final_rms_px, 1e-6);
}

TEST(IntrinsicsRefinementTest, HoldsTheGauge) {
  const Camera truth = TrueCamera();
  const Scene s = MakeScene(truth, 0.5, /*perturb=*/true);
  Camera start = truth;
  start.fx = 490;
  const IntrinsicsRefinementResult r = RefineIntrinsics(s.noisy, start);
  ASSERT_TRUE(r.success) << r.failure;
  // The first pose is constant; of the second, the largest translation
  // component (the scale) is.
  const Rigid3d& first = r.poses.at(0);
  EXPECT_EQ(first.translation, s.noisy.poses.at(0).translation);
  EXPECT_EQ(first.rotation.coeffs(), s.noisy.poses.at(0).rotation.normalized().coeffs());
  const Eigen::Vector3d& t_in = s.noisy.poses.at(1).translation;
  int largest = 0;
  t_in.cwiseAbs().maxCoeff(&largest);
  EXPECT_EQ(r.poses.at(1).translation[largest], t_in[largest]);
  // The others moved.
  EXPECT_NE(r.poses.at(5).translation, s.noisy.poses.at(5).translation);
}

TEST(IntrinsicsRefinementTest, FailsOnTooLittleData) {
  const Camera truth = TrueCamera();
  Scene s = MakeScene(truth, 0.5, /*perturb=*/false);
  // Two poses only.
  IntrinsicsRefinementProblem two = s.truth;
  std::vector<IntrinsicsObservation> kept;
  for (const IntrinsicsObservation& o : two.observations) {
    if (o.pose_id < 2) kept.push_back(o);
  }
  two.observations = kept;
  IntrinsicsRefinementResult r = RefineIntrinsics(two, truth);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.failure, "too few poses");
  EXPECT_EQ(r.camera.fx, truth.fx);

  IntrinsicsRefinementOptions options;
  options.min_observations = static_cast<int>(s.truth.observations.size()) + 1;
  r = RefineIntrinsics(s.truth, truth, options);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.failure, "too few observations");

  // Observations of unknown poses or points take no part.
  IntrinsicsRefinementProblem dangling = s.truth;
  IntrinsicsObservation o;
  o.pose_id = 99;
  o.point_id = 0;
  dangling.observations.push_back(o);
  o.pose_id = 0;
  o.point_id = 99999;
  dangling.observations.push_back(o);
  r = RefineIntrinsics(dangling, truth);
  ASSERT_TRUE(r.success) << r.failure;
  EXPECT_EQ(r.num_observations, static_cast<int>(s.truth.observations.size()));

  options = IntrinsicsRefinementOptions();
  options.max_iterations = 0;
  EXPECT_THROW(RefineIntrinsics(s.truth, truth, options), CheckError);
}

}  // namespace
}  // namespace slamdb
