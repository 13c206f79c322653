#include "estimators/p3p.h"

#include <random>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

namespace slamdb {
namespace {

Rigid3d RandomPose(std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Quaterniond q =
      Eigen::Quaterniond(n(*rng), n(*rng), n(*rng), n(*rng)).normalized();
  return Rigid3d(q, Eigen::Vector3d(n(*rng), n(*rng), n(*rng)));
}

// Three world points 1-10 m in front of `cam_from_world`, inside a 90
// degree field of view.
std::array<Eigen::Vector3d, 3> PointsInView(const Rigid3d& cam_from_world,
                                            std::mt19937* rng) {
  std::uniform_real_distribution<double> xy(-1.0, 1.0), depth(1.0, 10.0);
  const Rigid3d world_from_cam = cam_from_world.Inverse();
  std::array<Eigen::Vector3d, 3> points;
  for (Eigen::Vector3d& p : points) {
    const double z = depth(*rng);
    p = world_from_cam * Eigen::Vector3d(xy(*rng) * z, xy(*rng) * z, z);
  }
  return points;
}

double PoseDistance(const Rigid3d& a, const Rigid3d& b) {
  return a.rotation.angularDistance(b.rotation) +
         (a.translation - b.translation).norm();
}

TEST(SolveP3P, TheTruePoseIsAmongTheSolutionsAndEachFitsTheRays) {
  std::mt19937 rng(1);
  int found = 0;
  const int kTrials = 2000;
  for (int trial = 0; trial < kTrials; ++trial) {
    const Rigid3d truth = RandomPose(&rng);
    const std::array<Eigen::Vector3d, 3> points = PointsInView(truth, &rng);
    std::array<Eigen::Vector3d, 3> rays;
    for (int i = 0; i < 3; ++i) rays[i] = 2.5 * (truth * points[i]);  // Not unit.
    const std::vector<Rigid3d> poses = SolveP3P(rays, points);
    ASSERT_LE(poses.size(), 4u);
    double best = 1e9;
    for (const Rigid3d& pose : poses) {
      best = std::min(best, PoseDistance(pose, truth));
      for (int i = 0; i < 3; ++i) {
        const Eigen::Vector3d x = pose * points[i];
        EXPECT_GT(x.z() * rays[i].z(), 0) << trial;
        EXPECT_LT(x.normalized().cross(rays[i].normalized()).norm(), 1e-6) << trial;
      }
    }
    found += best < 1e-6;
  }
  // Near-degenerate draws (e.g. a cubic with a near-double root) may lose
  // precision; almost all must recover the truth.
  EXPECT_GE(found, kTrials * 995 / 1000);
}

TEST(SolveP3P, DegenerateConfigurationsGiveNoPose) {
  const std::array<Eigen::Vector3d, 3> rays = {
      Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0.1, 0, 1), Eigen::Vector3d(0, 0.1, 1)};
  const std::array<Eigen::Vector3d, 3> collinear = {
      Eigen::Vector3d(0, 0, 5), Eigen::Vector3d(1, 0, 5), Eigen::Vector3d(2, 0, 5)};
  EXPECT_TRUE(SolveP3P(rays, collinear).empty());
  const std::array<Eigen::Vector3d, 3> coincident = {
      Eigen::Vector3d(0, 0, 5), Eigen::Vector3d(0, 0, 5), Eigen::Vector3d(1, 0, 5)};
  EXPECT_TRUE(SolveP3P(rays, coincident).empty());
}

// Every exact pose OpenCV's AP3P finds (the solver PnP RANSAC used
// before), this solver finds too.
TEST(SolveP3P, FindsTheSolutionsOfOpenCv) {
  std::mt19937 rng(2);
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  int compared = 0, matched = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Rigid3d truth = RandomPose(&rng);
    const std::array<Eigen::Vector3d, 3> points = PointsInView(truth, &rng);
    std::array<Eigen::Vector3d, 3> rays;
    cv::Mat object(3, 3, CV_64F), image(3, 2, CV_64F);
    for (int i = 0; i < 3; ++i) {
      rays[i] = truth * points[i];
      for (int j = 0; j < 3; ++j) object.at<double>(i, j) = points[i](j);
      image.at<double>(i, 0) = rays[i].x() / rays[i].z();
      image.at<double>(i, 1) = rays[i].y() / rays[i].z();
    }
    std::vector<cv::Mat> rvecs, tvecs;
    const int n = cv::solveP3P(object, image, K, cv::noArray(), rvecs, tvecs,
                               cv::SOLVEPNP_AP3P);
    const std::vector<Rigid3d> poses = SolveP3P(rays, points);
    for (int s = 0; s < n; ++s) {
      cv::Mat R;
      cv::Rodrigues(rvecs[s], R);
      Eigen::Matrix3d rotation;
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) rotation(r, c) = R.at<double>(r, c);
      }
      const Rigid3d cv_pose(Eigen::Quaterniond(rotation),
                            Eigen::Vector3d(tvecs[s].at<double>(0), tvecs[s].at<double>(1),
                                            tvecs[s].at<double>(2)));
      // OpenCV also returns poses that do not fit (numerical failures):
      // only exact ones, in front of the camera, count.
      bool fits = true;
      for (int i = 0; i < 3; ++i) {
        const Eigen::Vector3d x = cv_pose * points[i];
        fits &= x.z() > 0 && x.normalized().cross(rays[i].normalized()).norm() < 1e-7;
      }
      if (!fits) continue;
      ++compared;
      for (const Rigid3d& pose : poses) {
        if (PoseDistance(pose, cv_pose) < 1e-5) {
          ++matched;
          break;
        }
      }
    }
  }
  ASSERT_GT(compared, 250);
  EXPECT_GE(matched, compared * 99 / 100) << compared;
}

}  // namespace
}  // namespace slamdb
