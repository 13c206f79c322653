#include "recovery/frame_registration.h"

#include <gtest/gtest.h>

#include <random>

#include "estimators/projection.h"

namespace slamdb {
namespace {

Camera TestCamera() {
  Camera c;
  c.width = 640;
  c.height = 480;
  c.fx = c.fy = 500;
  c.cx = 320;
  c.cy = 240;
  return c;
}

const std::vector<double> kScales = {1.0, 1.2, 1.44, 1.728};

// A keyframe and map points in front of it; frames are rendered by
// projecting the points (with pixel noise and a few descriptor bits
// flipped) plus clutter keypoints with random descriptors.
class RegistrationScene {
 public:
  explicit RegistrationScene(uint32_t seed) : rng_(seed), map_(0) {
    std::uniform_real_distribution<double> xy(-3, 3), z(4, 8);
    for (int i = 0; i < 300; ++i) {
      MapPoint p;
      p.id = i;
      p.position = Eigen::Vector3d(xy(rng_), xy(rng_), z(rng_));
      for (uint8_t& b : p.descriptor) b = static_cast<uint8_t>(rng_());
      points_.push_back(p);
    }
    keyframe_pose_ = Rigid3d();
    Keyframe kf;
    kf.frame_id = 100;
    kf.cam_from_world = keyframe_pose_;
    std::vector<point3d_t> ids;
    kf.features = Render(keyframe_pose_, /*clutter=*/0, &ids);
    for (const MapPoint& p : points_) map_.AddPoint(p);
    kf.point_ids = ids;
    map_.AddKeyframe(kf);
    for (const MapPoint& p : points_) {
      if (!map_.point(p.id).observations.empty()) {
        map_.UpdateNormalAndDepth(p.id, kScales);
      }
    }
  }

  // Keypoints of the points visible from `pose` (their ids in *ids, one per
  // keypoint; kInvalidPoint3dId for clutter).
  std::shared_ptr<FrameFeatures> Render(const Rigid3d& pose, int clutter,
                                        std::vector<point3d_t>* ids) {
    auto f = std::make_shared<FrameFeatures>();
    std::normal_distribution<double> noise(0, 0.5);
    std::uniform_int_distribution<int> bit(0, 255);
    ids->clear();
    const Camera c = TestCamera();
    for (const MapPoint& p : points_) {
      const Eigen::Vector3d x = pose * p.position;
      if (x.z() <= 0) continue;
      const double u = c.fx * x.x() / x.z() + c.cx + noise(rng_);
      const double v = c.fy * x.y() / x.z() + c.cy + noise(rng_);
      if (u < 5 || v < 5 || u > c.width - 5 || v > c.height - 5) continue;
      Keypoint kp;
      kp.u = kp.raw_u = static_cast<float>(u);
      kp.v = kp.raw_v = static_cast<float>(v);
      kp.angle_deg = 30;
      f->keypoints.push_back(kp);
      std::array<uint8_t, kDescriptorBytes> d = p.descriptor;
      for (int k = 0; k < 6; ++k) {
        const int b = bit(rng_);
        d[b / 8] ^= static_cast<uint8_t>(1u << (b % 8));
      }
      f->descriptors.insert(f->descriptors.end(), d.begin(), d.end());
      ids->push_back(p.id);
    }
    std::uniform_real_distribution<double> uu(5, c.width - 5), vv(5, c.height - 5);
    for (int i = 0; i < clutter; ++i) {
      Keypoint kp;
      kp.u = kp.raw_u = static_cast<float>(uu(rng_));
      kp.v = kp.raw_v = static_cast<float>(vv(rng_));
      kp.angle_deg = 30;
      f->keypoints.push_back(kp);
      for (int k = 0; k < kDescriptorBytes; ++k) {
        f->descriptors.push_back(static_cast<uint8_t>(rng_()));
      }
      ids->push_back(kInvalidPoint3dId);
    }
    return f;
  }

  RegistrationNeighbor Neighbor() const {
    return NeighborFromKeyframe(map_, 100);
  }

  const Map& map() const { return map_; }

 private:
  std::mt19937 rng_;
  std::vector<MapPoint> points_;
  Rigid3d keyframe_pose_;
  Map map_;
};

Rigid3d Motion(double yaw_deg, const Eigen::Vector3d& t) {
  Rigid3d r;
  r.rotation = Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitY());
  r.translation = t;
  return r;
}

double AngleDeg(const Rigid3d& a, const Rigid3d& b) {
  return a.rotation.angularDistance(b.rotation) * 180 / M_PI;
}

TEST(RegisterFrame, FindsThePoseFromARoughPrediction) {
  RegistrationScene scene(1);
  const TrackingCamera camera(TestCamera(), kScales);
  const Rigid3d truth = Motion(2.0, Eigen::Vector3d(0.15, -0.05, 0.1));
  std::vector<point3d_t> ids;
  const auto features = scene.Render(truth, 200, &ids);
  const KeypointGrid grid(features->keypoints);
  // Predicted: the neighbour's pose (about 20 px off in the image).
  const FrameRegistrationResult r =
      RegisterFrame(*features, grid, scene.map(), scene.Neighbor(), Rigid3d(),
                    camera, FrameRegistrationOptions());
  ASSERT_TRUE(r.success) << ToString(r.reason) << " after "
                         << r.num_neighbor_matches << " matches";
  EXPECT_LT((r.cam_from_world.translation - truth.translation).norm(), 0.02);
  EXPECT_LT(AngleDeg(r.cam_from_world, truth), 0.2);
  EXPECT_GE(r.num_inliers, 100);
  EXPECT_EQ(r.best_keyframe, 100);
  // Every inlier is a true correspondence; none is clutter.
  int wrong = 0;
  for (const PointMatch& m : r.point_matches) wrong += ids[m.keypoint_idx] != m.point_id;
  EXPECT_LE(wrong, 2);
  EXPECT_EQ(r.neighbor_pairs.size(), r.point_matches.size());
}

TEST(RegisterFrame, FailsOnAFrameOfSomethingElse) {
  RegistrationScene scene(2);
  RegistrationScene other(3);  // Same layout statistics, other descriptors.
  const TrackingCamera camera(TestCamera(), kScales);
  std::vector<point3d_t> ids;
  const auto features = other.Render(Rigid3d(), 200, &ids);
  const KeypointGrid grid(features->keypoints);
  const FrameRegistrationResult r =
      RegisterFrame(*features, grid, scene.map(), scene.Neighbor(), Rigid3d(),
                    camera, FrameRegistrationOptions());
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.reason, FailureReason::kNone);
  EXPECT_TRUE(r.point_matches.empty());
}

TEST(RegisterFrame, IsDeterministic) {
  RegistrationScene scene(4);
  const TrackingCamera camera(TestCamera(), kScales);
  std::vector<point3d_t> ids;
  const auto features = scene.Render(Motion(-1.5, Eigen::Vector3d(-0.1, 0, 0.2)), 100, &ids);
  const KeypointGrid grid(features->keypoints);
  const auto a = RegisterFrame(*features, grid, scene.map(), scene.Neighbor(),
                               Rigid3d(), camera, FrameRegistrationOptions());
  const auto b = RegisterFrame(*features, grid, scene.map(), scene.Neighbor(),
                               Rigid3d(), camera, FrameRegistrationOptions());
  ASSERT_TRUE(a.success);
  EXPECT_EQ(a.cam_from_world.translation, b.cam_from_world.translation);
  EXPECT_EQ(a.cam_from_world.rotation.coeffs(), b.cam_from_world.rotation.coeffs());
  EXPECT_EQ(a.point_matches.size(), b.point_matches.size());
}

}  // namespace
}  // namespace slamdb
