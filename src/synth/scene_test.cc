#include "synth/scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/features2d.hpp>
#include <vector>

#include "synth/synth_sequence.h"
#include "util/timer.h"

namespace slamdb {
namespace {

Camera SmallCamera(bool distortion) {
  Camera c;
  c.width = 320;
  c.height = 240;
  c.fx = c.fy = 256;
  c.cx = 159.5;
  c.cy = 119.5;
  if (distortion) {
    c.k1 = -0.25;
    c.k2 = 0.06;
    c.p1 = 2e-4;
    c.p2 = -1e-4;
  }
  return c;
}

SynthBox UniformBox(const Eigen::Vector3d& center, const Eigen::Vector3d& half,
                    bool inside, uint8_t grey) {
  SynthBox box;
  box.center = center;
  box.half_size = half;
  box.inside = inside;
  for (cv::Mat& t : box.textures) t = cv::Mat(8, 8, CV_8UC1, cv::Scalar(grey));
  return box;
}

// world_from_cam of a camera at `position` looking along world +y (z up),
// turned by `yaw` about world z and rolled by `roll` about its optical axis.
Rigid3d LookAlongY(const Eigen::Vector3d& position, double yaw, double roll) {
  Eigen::Matrix3d base;
  base << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
      base *
      Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return Rigid3d(Eigen::Quaterniond(r), position);
}

Eigen::Vector2d Project(const Camera& camera, const Rigid3d& world_from_cam,
                        const Eigen::Vector3d& world) {
  const Eigen::Vector3d x = world_from_cam.Inverse() * world;
  return camera.NormalizedToImage(x.head<2>() / x.z());
}

TEST(SceneTest, CastRayHitsTheNearestFaceAtTheRightPoint) {
  SynthScene scene;
  scene.AddBox(UniformBox({0, 0, 0}, {5, 5, 5}, true, 200));
  SynthBox box = UniformBox({0, 2, 0}, {0.5, 0.25, 0.5}, false, 40);
  box.yaw = 0.3;
  scene.AddBox(box);
  // Straight at the box centre: enters its -y face (local), 2 - 0.25 /
  // cos(0) along the local y axis, which is rotated by the yaw.
  const Eigen::Vector3d origin(0, 0, 0);
  const auto hit = scene.CastRay(origin, Eigen::Vector3d(0, 1, 0));
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->box, 1);
  EXPECT_EQ(hit->face, 2);  // axis 1 (y), negative side.
  const Eigen::Vector3d local = box.ToLocal(hit->point);
  EXPECT_NEAR(local.y(), -0.25, 1e-12);
  EXPECT_NEAR(hit->t, 2 - 0.25 / std::cos(0.3), 1e-12);
  // Away from the box: the room's far wall at y = +5 (exit face 3).
  const auto wall = scene.CastRay(origin, Eigen::Vector3d(0, -2, 0));
  ASSERT_TRUE(wall.has_value());
  EXPECT_EQ(wall->box, 0);
  EXPECT_EQ(wall->face, 2);
  EXPECT_NEAR(wall->t, 2.5, 1e-12);
  EXPECT_NEAR(wall->point.y(), -5, 1e-12);
}

TEST(SceneTest, RenderIsDeterministicAndDependsOnTheSeed) {
  const Camera camera = SmallCamera(false);
  const SynthScene a = MakeRoomScene(7), b = MakeRoomScene(7),
                   c = MakeRoomScene(8);
  const Rigid3d pose = RoomCameraPose(0.7);
  const cv::Mat ia = SceneRenderer(&a, camera).Render(pose);
  const cv::Mat ib = SceneRenderer(&b, camera).Render(pose);
  const cv::Mat ic = SceneRenderer(&c, camera).Render(pose);
  EXPECT_EQ(cv::norm(ia, ib, cv::NORM_INF), 0);
  EXPECT_GT(cv::norm(ia, ic, cv::NORM_L1) / ia.total(), 10.0);
}

// Renders a dark box in front of a bright wall and finds its edges with
// sub-pixel accuracy (the dark coverage summed across the edge); they must lie
// where Camera projects the box's corners.
void CheckEdgesProjectWhereCameraSays(bool distortion) {
  const Camera camera = SmallCamera(distortion);
  SynthScene scene;
  scene.AddBox(UniformBox({0, 0, 1.5}, {6, 6, 3}, true, 200));
  // The camera is between the box's side planes, so its front face's
  // vertical edges are the silhouette.
  const Eigen::Vector3d center(0.8, 3, 1.4), half(0.5, 0.3, 0.4);
  scene.AddBox(UniformBox(center, half, false, 40));
  const Rigid3d world_from_cam = LookAlongY({0.35, 0, 1.45}, -0.04, 0.03);
  RenderOptions options;
  options.supersampling = 8;
  const cv::Mat image =
      SceneRenderer(&scene, camera, options).Render(world_from_cam);

  int checked = 0;
  double max_error = 0;
  const double y_front = center.y() - half.y();
  for (int i = -3; i <= 3; ++i) {
    const double z = center.z() + 0.1 * i;
    for (int side = 0; side < 2; ++side) {
      const double x = center.x() + (side ? half.x() : -half.x());
      const Eigen::Vector2d p =
          Project(camera, world_from_cam, {x, y_front, z});
      // Integrate along the row through the edge at p: the row index must be
      // an integer, so take the edge point on that row by a second
      // projection along the (straight in the world) edge.
      const int v = static_cast<int>(std::lround(p.y()));
      double lo = z - 0.05, hi = z + 0.05;
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        const double vm =
            Project(camera, world_from_cam, {x, y_front, mid}).y();
        (vm > v ? lo : hi) = mid;  // Image v grows as world z falls.
      }
      const double u_edge =
          Project(camera, world_from_cam, {x, y_front, 0.5 * (lo + hi)}).x();
      const int u0 = static_cast<int>(std::lround(u_edge)) - 4;
      const int u1 = u0 + 8;
      double dark = 0;
      for (int u = u0; u <= u1; ++u) {
        dark += (200.0 - image.at<uint8_t>(v, u)) / 160.0;
      }
      // Left edge: dark right of it; right edge: dark left of it.
      const double measured = side ? u0 - 0.5 + dark : u1 + 0.5 - dark;
      max_error = std::max(max_error, std::abs(measured - u_edge));
      ++checked;
    }
  }
  ::testing::Test::RecordProperty("max_edge_error_px",
                                  std::to_string(max_error));
  EXPECT_EQ(checked, 14);
  EXPECT_LT(max_error, 0.15)
      << (distortion ? "with" : "without") << " distortion";
}

TEST(SceneTest, EdgesProjectWhereCameraSays) {
  CheckEdgesProjectWhereCameraSays(false);
}

TEST(SceneTest, EdgesProjectWhereCameraSaysWithDistortion) {
  CheckEdgesProjectWhereCameraSays(true);
}

TEST(SceneTest, RoomViewsAreCornerRichEverywhere) {
  SynthSequenceOptions options;
  options.distortion = true;
  const Camera camera = SynthCamera(options);
  const SynthScene scene = MakeRoomScene(0);
  const SceneRenderer renderer(&scene, camera);
  for (double t : {0.0, 3.0, 6.0, 9.0}) {
    Timer timer;
    const cv::Mat image = renderer.Render(RoomCameraPose(t));
    RecordProperty("render_ms_t" + std::to_string(static_cast<int>(t)),
                   std::to_string(timer.ElapsedMs()));
    std::vector<cv::KeyPoint> corners;
    cv::FAST(image, corners, 20, true);
    EXPECT_GT(corners.size(), 500u) << "t = " << t;
    // Spread: most cells of a 4 x 4 grid have corners.
    int cells[16] = {0};
    for (const cv::KeyPoint& k : corners) {
      ++cells[static_cast<int>(k.pt.y * 4 / image.rows) * 4 +
              static_cast<int>(k.pt.x * 4 / image.cols)];
    }
    int populated = 0;
    for (int c : cells) populated += c >= 10;
    EXPECT_GE(populated, 14) << "t = " << t;
  }
}

TEST(SceneTest, CameraPathStaysInFreeSpaceWithParallaxAndATurn) {
  const SynthScene scene = MakeRoomScene(0);
  double min_yaw = 0, max_yaw = 0;
  for (int i = 0; i <= 12 * 30; ++i) {
    const double t = i / 30.0;
    const Rigid3d pose = RoomCameraPose(t);
    EXPECT_TRUE(scene.IsFreeSpace(pose.translation, 0.5)) << "t = " << t;
    // Looking roughly horizontally and slightly down.
    const Eigen::Vector3d forward = pose.rotation * Eigen::Vector3d::UnitZ();
    EXPECT_LT(forward.z(), 0.0) << "t = " << t;
    EXPECT_GT(forward.z(), -0.4) << "t = " << t;
    const double yaw = std::atan2(-forward.x(), forward.y()) * 180 / M_PI;
    min_yaw = std::min(min_yaw, yaw);
    max_yaw = std::max(max_yaw, yaw);
    // Smooth: under 2 degrees and 4 cm per frame at 30 fps.
    const Rigid3d next = RoomCameraPose(t + 1 / 30.0);
    EXPECT_LT(RotationAngleDeg(pose.rotation, next.rotation), 2.0);
    EXPECT_LT((pose.translation - next.translation).norm(), 0.04);
  }
  EXPECT_LT(min_yaw, -70);
  EXPECT_GT(max_yaw, 70);
  // Monocular initialization: 30 cm of baseline within the first second.
  EXPECT_GT(
      (RoomCameraPose(1.0).translation - RoomCameraPose(0).translation).norm(),
      0.3);
}

TEST(SceneTest, LoopPathCirclesInFreeSpaceLookingOutwardAndCloses) {
  const SynthScene scene = MakeRoomScene(0);
  const double period = 25;
  for (int i = 0; i <= 25 * 30; ++i) {
    const double t = i / 30.0;
    const Rigid3d pose = RoomLoopPose(t, period);
    EXPECT_TRUE(scene.IsFreeSpace(pose.translation, 0.5)) << "t = " << t;
    // Looking outward (away from the centre) and slightly down.
    const Eigen::Vector3d forward = pose.rotation * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d outward = pose.translation - Eigen::Vector3d(0, 0.5, 1.35);
    EXPECT_GT(forward.dot(outward.normalized()), 0.99) << "t = " << t;
    EXPECT_LT(forward.z(), 0.0);
    const Rigid3d next = RoomLoopPose(t + 1 / 30.0, period);
    EXPECT_LT(RotationAngleDeg(pose.rotation, next.rotation), 1.0);
    EXPECT_LT((pose.translation - next.translation).norm(), 0.01);
  }
  // A lap ends where it began.
  const Rigid3d start = RoomLoopPose(0, period), end = RoomLoopPose(period, period);
  EXPECT_LT((start.translation - end.translation).norm(), 1e-9);
  EXPECT_LT(RotationAngleDeg(start.rotation, end.rotation), 1e-6);
  // Half a lap: the opposite side, looking the other way.
  const Rigid3d half = RoomLoopPose(period / 2, period);
  EXPECT_NEAR((half.translation - start.translation).norm(), 1.6, 1e-9);
  EXPECT_NEAR(RotationAngleDeg(start.rotation, half.rotation), 180, 1e-6);
}

}  // namespace
}  // namespace slamdb
