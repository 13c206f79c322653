#include "geometry/camera.h"

#include <gtest/gtest.h>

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
