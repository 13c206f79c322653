#include "app/self_calibration.h"

#include <gtest/gtest.h>

namespace slamdb {
namespace {

Camera VamrLike() {
  Camera c;
  c.width = 752;
  c.height = 480;
  c.fx = c.fy = 420;
  c.cx = 376;
  c.cy = 240;
  c.k1 = -0.3;
  c.k2 = 0.08;
  return c;
}

TEST(CameraConvergedTest, TheSameCameraHasConverged) {
  EXPECT_TRUE(CameraConverged(VamrLike(), VamrLike()));
}

TEST(CameraConvergedTest, AFocalLengthChangeCountsAtTheCorners) {
  // Half diagonal 446 px; 1% of it is 4.5 px. fx 0.5% moves the undistorted
  // corners by about 0.5% of their radius, 2% by about 2%.
  Camera refined = VamrLike();
  refined.fx = refined.fy = 420 * 1.005;
  EXPECT_TRUE(CameraConverged(VamrLike(), refined));
  refined.fx = refined.fy = 420 * 1.02;
  EXPECT_FALSE(CameraConverged(VamrLike(), refined));
}

TEST(CameraConvergedTest, ADistortionChangeAloneIsNotConverged) {
  // fx the same: k1 moved by 0.03, as a guessed camera's passes do on
  // vamr_desk; a test of the focal length alone would stop here.
  Camera refined = VamrLike();
  refined.k1 = -0.27;
  EXPECT_FALSE(CameraConverged(VamrLike(), refined));
  refined.k1 = -0.2995;
  EXPECT_TRUE(CameraConverged(VamrLike(), refined));
  // A looser tolerance accepts more.
  refined.k1 = -0.27;
  EXPECT_TRUE(CameraConverged(VamrLike(), refined, 0.2));
}

TEST(CameraConvergedTest, APrincipalPointShiftCounts) {
  Camera refined = VamrLike();
  refined.cx += 6;  // 1.3% of the half diagonal.
  EXPECT_FALSE(CameraConverged(VamrLike(), refined));
  refined.cx = VamrLike().cx + 2;
  EXPECT_TRUE(CameraConverged(VamrLike(), refined));
}

}  // namespace
}  // namespace slamdb
