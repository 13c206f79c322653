#include "synth/warp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "geometry/rigid3.h"
#include "synth/perturb.h"
#include "synth/texture.h"

namespace slamdb {
namespace {

Camera TestCamera(bool distortion) {
  Camera c;
  c.width = 320;
  c.height = 240;
  c.fx = 260;
  c.fy = 255;
  c.cx = 161.3;
  c.cy = 118.2;
  if (distortion) {
    c.k1 = -0.28;
    c.k2 = 0.07;
    c.p1 = 3e-4;
    c.p2 = -2e-4;
  }
  return c;
}

cv::Mat TestImage(const Camera& camera) {
  cv::Mat image = MakeProceduralTexture(camera.width, camera.height, 11, 10);
  cv::GaussianBlur(image, image, cv::Size(0, 0), 1.0);
  return image;
}

Eigen::Quaterniond TestRotation() {
  return Eigen::Quaterniond(Eigen::AngleAxisd(
      8 * M_PI / 180, Eigen::Vector3d(0.2, 1, 0.1).normalized()));
}

TEST(WarpTest, UndistortedWarpIsTheHomographyKRKinv) {
  const Camera camera = TestCamera(false);
  const RotationWarper warper(camera);
  const Eigen::Quaterniond q = TestRotation();
  const Eigen::Matrix3d h =
      camera.K() * q.toRotationMatrix() * camera.K().inverse();
  for (double u = 0; u < camera.width; u += 37) {
    for (double v = 0; v < camera.height; v += 29) {
      const auto p = warper.SourcePixel({u, v}, q);
      ASSERT_TRUE(p.has_value());
      const Eigen::Vector3d x = h * Eigen::Vector3d(u, v, 1);
      EXPECT_NEAR(p->x(), x.x() / x.z(), 1e-9);
      EXPECT_NEAR(p->y(), x.y() / x.z(), 1e-9);
    }
  }
}

// The pose convention: a world point seen by the rotated camera
// (world_from_out = world_from_src * R) at pixel p is seen by the source at
// SourcePixel(p, R), with and without distortion.
void CheckPoseConvention(bool distortion) {
  const Camera camera = TestCamera(distortion);
  const RotationWarper warper(camera);
  const Rigid3d world_from_src(Eigen::Quaterniond(Eigen::AngleAxisd(
                                   0.7, Eigen::Vector3d(1, 2, 3).normalized())),
                               Eigen::Vector3d(0.4, -1.0, 2.0));
  for (int step = 0; step < 9; ++step) {
    const Eigen::Quaterniond src_from_out =
        RotationSegmentRotation(15, step, 9);
    const Rigid3d world_from_out =
        world_from_src * Rigid3d(src_from_out, Eigen::Vector3d::Zero());
    for (const Eigen::Vector3d& in_src :
         {Eigen::Vector3d(0.1, 0.05, 2.0), Eigen::Vector3d(-0.3, 0.2, 3.5),
          Eigen::Vector3d(0.4, -0.25, 1.5)}) {
      const Eigen::Vector3d world = world_from_src * in_src;
      const Eigen::Vector3d in_out = world_from_out.Inverse() * world;
      const Eigen::Vector2d p_out =
          camera.NormalizedToImage(in_out.head<2>() / in_out.z());
      const Eigen::Vector2d p_src =
          camera.NormalizedToImage(in_src.head<2>() / in_src.z());
      const auto sampled = warper.SourcePixel(p_out, src_from_out);
      ASSERT_TRUE(sampled.has_value());
      EXPECT_NEAR((*sampled - p_src).norm(), 0, 1e-6);
    }
  }
}

// A pinhole sequence seen through a fisheye (slamdb_perturb --recamera): each
// output pixel samples where its fisheye ray falls in the source, and a
// source pixel's content lands where the fisheye sees its ray.
TEST(WarpTest, TwoCamerasSampleAlongTheOutputCamerasRays) {
  const Camera source = TestCamera(true);
  Camera fisheye = source;
  fisheye.model = CameraModel::kKannalaBrandt;
  fisheye.p1 = fisheye.p2 = 0;
  fisheye.k1 = 0.02;
  fisheye.k2 = -0.005;
  fisheye.k3 = 0.001;
  fisheye.k4 = 0;
  fisheye.width = 300;  // The two sizes may differ.
  fisheye.cx = 149.5;
  const RotationWarper warper(source, fisheye);
  EXPECT_EQ(warper.camera().width, 300);
  for (const Eigen::Vector2d& out_px : {Eigen::Vector2d(10, 12), Eigen::Vector2d(149.5, 119),
                                       Eigen::Vector2d(290, 230)}) {
    const std::optional<Eigen::Vector2d> src_px =
        warper.SourcePixel(out_px, Eigen::Quaterniond::Identity());
    ASSERT_TRUE(src_px);
    const Eigen::Vector2d expected =
        source.NormalizedToImage(fisheye.ImageToNormalized(out_px));
    EXPECT_LT((*src_px - expected).norm(), 1e-9);
  }
  // A bright dot in the source shows at the fisheye pixel of its ray.
  cv::Mat src(source.height, source.width, CV_8UC1, cv::Scalar(0));
  const Eigen::Vector2d dot(60, 50);
  cv::circle(src, cv::Point(60, 50), 2, cv::Scalar(255), cv::FILLED);
  const cv::Mat out = warper.Warp(src, Eigen::Quaterniond::Identity());
  EXPECT_EQ(out.cols, 300);
  const Eigen::Vector2d at = fisheye.NormalizedToImage(source.ImageToNormalized(dot));
  EXPECT_GT(out.at<uint8_t>(static_cast<int>(std::lround(at.y())),
                            static_cast<int>(std::lround(at.x()))),
            200);
}

TEST(WarpTest, RotatedPoseIsSourceComposedWithR) { CheckPoseConvention(false); }

TEST(WarpTest, RotatedPoseIsSourceComposedWithRWithDistortion) {
  CheckPoseConvention(true);
}

TEST(WarpTest, RotationSegmentGoesOutToDegAndBackSmoothly) {
  for (int count : {21, 12, 1}) {
    double max_deg = 0, prev = 0;
    for (int k = 0; k < count; ++k) {
      const Eigen::AngleAxisd aa(RotationSegmentRotation(15, k, count));
      const double deg = aa.angle() * 180 / M_PI;
      EXPECT_NEAR(std::abs(aa.axis().y()), 1.0, 1e-9);
      if (count > 2) {
        EXPECT_LT(std::abs(deg - prev), 4.0);  // Smooth steps.
      }
      max_deg = std::max(max_deg, deg);
      prev = deg;
    }
    EXPECT_NEAR(max_deg, 15.0, 1e-9) << count;  // Out to DEG exactly...
    if (count > 2) {
      EXPECT_LT(prev, 3.0) << count;  // ...and back.
    }
  }
}

// Warping by R then by R^-1 gives the original back (up to two bilinear
// resamplings) wherever both warps had a source; warping by R twice does not.
void CheckRoundTrip(bool distortion) {
  const Camera camera = TestCamera(distortion);
  const RotationWarper warper(camera);
  const cv::Mat image = TestImage(camera);
  const Eigen::Quaterniond q = TestRotation();
  double valid = 0;
  const cv::Mat once = warper.Warp(image, q, false, &valid);
  EXPECT_GT(valid, 0.5);
  EXPECT_LT(valid, 0.95);
  const cv::Mat back = warper.Warp(once, q.conjugate());
  const cv::Mat twice = warper.Warp(once, q);
  // Pixels whose round trip stayed inside the image, two pixels in.
  const cv::Mat white(image.size(), CV_8UC1, cv::Scalar(255));
  cv::Mat mask = warper.Warp(warper.Warp(white, q), q.conjugate()) == 255;
  cv::erode(mask, mask, cv::Mat(), cv::Point(-1, -1), 2);
  ASSERT_GT(cv::countNonZero(mask), 0.4 * image.total());
  cv::Mat diff_back, diff_twice;
  cv::absdiff(back, image, diff_back);
  cv::absdiff(twice, image, diff_twice);
  EXPECT_LT(cv::mean(diff_back, mask)[0], 3.0);
  EXPECT_GT(cv::mean(diff_twice, mask)[0], 15.0);
}

TEST(WarpTest, RotationThenInverseReturnsTheImage) { CheckRoundTrip(false); }

TEST(WarpTest, RotationThenInverseReturnsTheImageWithDistortion) {
  CheckRoundTrip(true);
}

TEST(WarpTest, PixelsWithoutSourceAreBlack) {
  const Camera camera = TestCamera(true);
  const RotationWarper warper(camera);
  const cv::Mat white(camera.height, camera.width, CV_8UC1, cv::Scalar(255));
  // 20 degrees of yaw about the camera's y axis: the left side of the output
  // looks beyond the source's left border.
  const Eigen::Quaterniond q(
      Eigen::AngleAxisd(-20 * M_PI / 180, Eigen::Vector3d::UnitY()));
  double valid = 0;
  const cv::Mat out = warper.Warp(white, q, false, &valid);
  EXPECT_EQ(out.at<uint8_t>(120, 2), 0);
  EXPECT_EQ(out.at<uint8_t>(120, 318), 255);
  EXPECT_NEAR(valid, cv::countNonZero(out) / static_cast<double>(out.total()),
              1e-9);
  EXPECT_FALSE(warper.SourcePixel({0, 120}, q).has_value());
}

// Jitter rotations move no pixel more than the bound, checked on a dense
// grid with the camera model directly.
TEST(WarpTest, StandbyJitterStaysWithinTheBound) {
  for (bool distortion : {false, true}) {
    const Camera camera = TestCamera(distortion);
    const RotationWarper warper(camera);
    for (uint64_t seed = 0; seed < 8; ++seed) {
      const Eigen::Quaterniond q = StandbyJitterRotation(warper, 0.3, seed);
      double max_px = 0;
      for (int v = 0; v < camera.height; v += 2) {
        for (int u = 0; u < camera.width; u += 2) {
          const Eigen::Vector2d n = camera.ImageToNormalized({u, v});
          const Eigen::Vector3d r = q * Eigen::Vector3d(n.x(), n.y(), 1);
          const Eigen::Vector2d p =
              camera.NormalizedToImage(r.head<2>() / r.z());
          max_px = std::max(max_px, (p - Eigen::Vector2d(u, v)).norm());
        }
      }
      EXPECT_LE(max_px, 0.3) << "seed " << seed;
      EXPECT_GT(max_px, 0.3 * 0.25) << "seed " << seed;  // It does move.
    }
  }
  const RotationWarper warper(TestCamera(false));
  EXPECT_EQ(StandbyJitterRotation(warper, 0.0, 1)
                .angularDistance(Eigen::Quaterniond::Identity()),
            0.0);
}

}  // namespace
}  // namespace slamdb
