#include "geometry/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include <opencv2/calib3d.hpp>

namespace slamdb {
namespace {

Camera VamrLike() {
  Camera c;
  c.width = 752;
  c.height = 480;
  c.fx = 420.5;
  c.fy = 420.6;
  c.cx = 355.2;
  c.cy = 250.3;
  c.k1 = -0.2967;
  c.k2 = 0.0809;
  c.p1 = 1e-3;
  c.p2 = -5e-4;
  return c;
}

TEST(Camera, UndistortInvertsDistortOverTheImage) {
  const Camera c = VamrLike();
  for (int y = 0; y < c.height; y += 40) {
    for (int x = 0; x < c.width; x += 40) {
      const Eigen::Vector2d px(x, y);
      const Eigen::Vector2d n = c.ImageToNormalized(px);
      EXPECT_LT((c.NormalizedToImage(n) - px).norm(), 1e-6) << x << "," << y;
    }
  }
}

// A 752x480 fisheye seeing about 150 degrees across the diagonal.
Camera FisheyeLike() {
  Camera c;
  c.model = CameraModel::kKannalaBrandt;
  c.width = 752;
  c.height = 480;
  c.fx = 300.5;
  c.fy = 301.2;
  c.cx = 377.1;
  c.cy = 238.6;
  c.k1 = 0.012;
  c.k2 = -0.004;
  c.k3 = 0.0011;
  c.k4 = -0.0002;
  return c;
}

TEST(Camera, KannalaBrandtIsOpenCvsFisheye) {
  const Camera c = FisheyeLike();
  EXPECT_EQ(c.ModelName(), "OPENCV_FISHEYE");
  EXPECT_TRUE(c.HasDistortion());
  EXPECT_EQ(c.Validate(), "");
  const cv::Matx33d K(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  const cv::Vec4d D(c.k1, c.k2, c.k3, c.k4);
  std::vector<cv::Point2d> normalized, image;
  for (double x = -2.5; x <= 2.5; x += 0.5) {
    for (double y = -1.5; y <= 1.5; y += 0.5) normalized.emplace_back(x, y);
  }
  cv::fisheye::distortPoints(normalized, image, K, D);
  for (size_t i = 0; i < normalized.size(); ++i) {
    const Eigen::Vector2d px = c.NormalizedToImage({normalized[i].x, normalized[i].y});
    EXPECT_NEAR(px.x(), image[i].x, 1e-9) << i;
    EXPECT_NEAR(px.y(), image[i].y, 1e-9) << i;
  }
}

TEST(Camera, KannalaBrandtUndistortInvertsDistortOverTheImage) {
  const Camera c = FisheyeLike();
  double max_angle = 0;
  for (int y = 0; y < c.height; y += 30) {
    for (int x = 0; x < c.width; x += 30) {
      const Eigen::Vector2d px(x, y);
      const Eigen::Vector2d n = c.ImageToNormalized(px);
      max_angle = std::max(max_angle, std::atan(n.norm()));
      EXPECT_LT((c.NormalizedToImage(n) - px).norm(), 1e-6) << x << "," << y;
    }
  }
  EXPECT_GT(max_angle * 180 / M_PI, 60);  // The test covers a wide field of view.
  // At the axis, and a ray of 90 degrees or more has no normalized point.
  EXPECT_LT((c.ImageToNormalized({c.cx, c.cy})).norm(), 1e-12);
  EXPECT_TRUE(std::isfinite(c.Undistort({3.0, 0}).x()));
}

TEST(Camera, ValidateKeepsEachModelsCoefficients) {
  Camera c = FisheyeLike();
  c.p1 = 1e-3;
  EXPECT_NE(c.Validate().find("p1, p2"), std::string::npos);
  c = VamrLike();
  c.k4 = 0.1;
  EXPECT_NE(c.Validate().find("k4"), std::string::npos);
}

TEST(Camera, GuessedCameraSeesEightyDegreesAcross) {
  const Camera c = GuessedCamera(752, 480);
  EXPECT_DOUBLE_EQ(c.fx, 0.6 * 752);
  EXPECT_DOUBLE_EQ(c.fy, c.fx);
  // The centre of 752 pixels numbered 0..751.
  EXPECT_DOUBLE_EQ(c.cx, 375.5);
  EXPECT_DOUBLE_EQ(c.cy, 239.5);
  EXPECT_FALSE(c.HasDistortion());
  EXPECT_EQ(c.Validate(), "");
  EXPECT_DOUBLE_EQ(GuessedCamera(480, 640).fx, 0.6 * 640);
}

TEST(Camera, PinholeHasNoDistortion) {
  Camera c = VamrLike();
  c.k1 = c.k2 = c.p1 = c.p2 = 0;
  EXPECT_EQ(c.ModelName(), "PINHOLE");
  const Eigen::Vector2d px(100.25, 33.5);
  EXPECT_LT((c.ImageToUndistorted(px) - px).norm(), 1e-12);
}

TEST(Camera, ValidateNamesTheProblem) {
  Camera c = VamrLike();
  EXPECT_EQ(c.Validate(), "");
  c.fx = 0;
  EXPECT_NE(c.Validate().find("fx"), std::string::npos);
  c = VamrLike();
  c.width = -1;
  EXPECT_NE(c.Validate().find("size"), std::string::npos);
}

}  // namespace
}  // namespace slamdb
