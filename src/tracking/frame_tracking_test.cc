#include "tracking/frame_tracking.h"

#include <gtest/gtest.h>

#include "tracking/local_map.h"
#include "estimators/projection.h"
#include "tracking/tracking_test_util.h"

namespace slamdb {
namespace {

double PositionError(const Rigid3d& a, const Rigid3d& b) {
  return (a.Inverse().translation - b.Inverse().translation).norm();
}

// A ground-truth map of three keyframes along +x; frames nearby are tracked
// against it.
class FrameTrackingTest : public ::testing::Test {
 protected:
  FrameTrackingTest()
      : world_(test::MakeWorld(2500)),
        camera_(test::TestCamera(), test::TestScaleFactors()) {
    for (int k = 0; k < 3; ++k) {
      keyframes_.push_back(test::RenderFrame(
          world_, test::LookingForward({0.3 * k, 0, 0}, 2.0 * k), 10 * k, k));
    }
    map_ = test::GroundTruthMap(world_, keyframes_);
  }

  // A tracked frame of the ground-truth keyframe k (all its points matched).
  TrackedFrame KeyframeAsFrame(int k) const {
    TrackedFrame f = TrackedFrame::FromFrame(keyframes_[k].frame);
    f.cam_from_world = keyframes_[k].cam_from_world;
    f.point_ids = map_.keyframe(keyframes_[k].frame.id).point_ids;
    return f;
  }

  test::SyntheticWorld world_;
  TrackingCamera camera_;
  std::vector<test::SyntheticFrame> keyframes_;
  Map map_{0};
};

TEST_F(FrameTrackingTest, MotionModelTracksFromPrediction) {
  const Rigid3d truth = test::LookingForward({0.05, 0.02, 0.03}, 0.5);
  const test::SyntheticFrame f = test::RenderFrame(world_, truth, 1, 0.1);
  TrackedFrame frame = TrackedFrame::FromFrame(f.frame);
  frame.cam_from_world = keyframes_[0].cam_from_world;  // Off by ~6 cm.
  const StageResult result =
      TrackWithMotionModel(map_, KeyframeAsFrame(0), camera_,
                           MotionModelOptions(), PoseOptimizationOptions(), &frame);
  ASSERT_TRUE(result.success);
  EXPECT_GT(result.num_inliers, 300);
  EXPECT_LT(PositionError(frame.cam_from_world, truth), 0.01);
  EXPECT_LT(RotationAngleDeg(frame.cam_from_world.rotation, truth.rotation), 0.1);
  // Matches are right (the ground truth says which point a keypoint sees).
  int wrong = 0;
  for (int i = 0; i < frame.NumKeypoints(); ++i) {
    if (frame.point_ids[i] != kInvalidPoint3dId) {
      wrong += frame.point_ids[i] != f.point_of_keypoint[i];
    }
  }
  EXPECT_LE(wrong, result.num_inliers / 100);
}

TEST_F(FrameTrackingTest, MotionModelFailsFarFromPrediction) {
  const Rigid3d truth = test::LookingForward({0, 0, 0}, 20.0);
  const test::SyntheticFrame f = test::RenderFrame(world_, truth, 1, 0.1);
  TrackedFrame frame = TrackedFrame::FromFrame(f.frame);
  frame.cam_from_world = keyframes_[0].cam_from_world;
  const StageResult result =
      TrackWithMotionModel(map_, KeyframeAsFrame(0), camera_,
                           MotionModelOptions(), PoseOptimizationOptions(), &frame);
  EXPECT_FALSE(result.success);
  EXPECT_EQ(result.reason, FailureReason::kTooFewMatches);
}

TEST_F(FrameTrackingTest, MotionModelSkipsPointsGoneFromMap) {
  Map map = map_;
  TrackedFrame last = KeyframeAsFrame(0);
  for (point3d_t id : last.MatchedPointIds()) map.ErasePoint(id);
  const test::SyntheticFrame f =
      test::RenderFrame(world_, keyframes_[0].cam_from_world, 1, 0.1);
  TrackedFrame frame = TrackedFrame::FromFrame(f.frame);
  frame.cam_from_world = keyframes_[0].cam_from_world;
  const StageResult result = TrackWithMotionModel(
      map, last, camera_, MotionModelOptions(), PoseOptimizationOptions(), &frame);
  EXPECT_FALSE(result.success);
  EXPECT_EQ(result.num_matches, 0);
}

TEST_F(FrameTrackingTest, ReferenceKeyframeTracksWithoutPrediction) {
  const Rigid3d truth = test::LookingForward({0.4, -0.05, 0.1}, 3.0);
  const test::SyntheticFrame f = test::RenderFrame(world_, truth, 11, 1.1);
  TrackedFrame frame = TrackedFrame::FromFrame(f.frame);
  frame.cam_from_world = keyframes_[0].cam_from_world;  // Off by 40 cm, 3 deg.
  const Keyframe& ref = map_.keyframe(10);
  const StageResult result = TrackReferenceKeyframe(
      map_, ref, camera_, ReferenceKeyframeOptions(), PoseOptimizationOptions(),
      &frame);
  ASSERT_TRUE(result.success);
  EXPECT_GT(result.num_inliers, 200);
  EXPECT_LT(PositionError(frame.cam_from_world, truth), 0.01);
  // Garbage does not match the keyframe.
  TrackedFrame garbage = TrackedFrame::FromFrame(test::GarbageFrame(12, 1.2).frame);
  const StageResult bad = TrackReferenceKeyframe(
      map_, ref, camera_, ReferenceKeyframeOptions(), PoseOptimizationOptions(),
      &garbage);
  EXPECT_FALSE(bad.success);
  EXPECT_EQ(bad.reason, FailureReason::kTooFewMatches);
  EXPECT_EQ(garbage.NumMatches(), 0);
}

TEST_F(FrameTrackingTest, LocalMapAddsMatchesAndRefinesPose) {
  const Rigid3d truth = test::LookingForward({0.45, 0.05, 0.05}, 3.0);
  const test::SyntheticFrame f = test::RenderFrame(world_, truth, 15, 1.5);
  TrackedFrame frame = TrackedFrame::FromFrame(f.frame);
  // A rough pose and 40 correct matches to start from.
  frame.cam_from_world = test::LookingForward({0.46, 0.04, 0.06}, 3.1);
  int seeded = 0;
  for (int i = 0; i < frame.NumKeypoints() && seeded < 40; ++i) {
    const int p = f.point_of_keypoint[i];
    if (p >= 0 && map_.HasPoint(p) && map_.point(p).observations.count(20)) {
      frame.point_ids[i] = p;
      ++seeded;
    }
  }
  ASSERT_EQ(seeded, 40);
  const LocalMapTrackingResult result =
      TrackLocalMap(map_, camera_, LocalMapOptions(), PoseOptimizationOptions(),
                    1.0, 30, &frame);
  ASSERT_TRUE(result.stage.success);
  EXPECT_GT(result.stage.num_inliers, 400);
  EXPECT_LT(PositionError(frame.cam_from_world, truth), 0.005);
  EXPECT_EQ(result.local_map.best_keyframe, 20);
  EXPECT_EQ(result.local_map.keyframes.size(), 3u);  // Its covisible ones too.
  EXPECT_GE(result.visible.size(), static_cast<size_t>(result.stage.num_inliers));
  int wrong = 0;
  for (int i = 0; i < frame.NumKeypoints(); ++i) {
    if (frame.point_ids[i] != kInvalidPoint3dId) {
      wrong += frame.point_ids[i] != f.point_of_keypoint[i];
    }
  }
  EXPECT_LE(wrong, result.stage.num_inliers / 100);
}

TEST_F(FrameTrackingTest, BuildLocalMapBoundsKeyframes) {
  LocalMapOptions options;
  options.max_keyframes = 1;
  const LocalMap local =
      BuildLocalMap(map_, map_.keyframe(0).point_ids, options);
  ASSERT_EQ(local.keyframes.size(), 1u);
  EXPECT_EQ(local.keyframes[0], 0);
  EXPECT_EQ(local.best_keyframe, 0);
  EXPECT_TRUE(std::is_sorted(local.points.begin(), local.points.end()));
  EXPECT_EQ(local.points.size(),
            static_cast<size_t>(map_.keyframe(0).NumTrackedPoints()));
  EXPECT_EQ(BuildLocalMap(map_, {}, options).best_keyframe, kInvalidFrameId);
}

TEST(ProjectionTest, VisibilityTest) {
  const TrackingCamera camera(test::TestCamera(), test::TestScaleFactors());
  MapPoint point;
  point.position = Eigen::Vector3d(0, 0, 5);
  point.normal = Eigen::Vector3d::UnitZ();
  point.max_distance = 6;
  point.min_distance = 6 / std::pow(1.2, 7);
  const Rigid3d at_origin;
  const Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  const VisibilityOptions options;
  const std::optional<PointInView> view =
      ProjectIfVisible(point, at_origin, origin, camera, options);
  ASSERT_TRUE(view.has_value());
  EXPECT_NEAR(view->uv.x(), 320, 1e-9);
  EXPECT_NEAR(view->uv.y(), 240, 1e-9);
  EXPECT_EQ(view->octave, 1);  // ceil(log(6/5)/log(1.2)).
  // Behind the camera.
  const Rigid3d turned = test::LookingForward(origin, 180);
  EXPECT_FALSE(ProjectIfVisible(point, turned, origin, camera, options));
  // Too far (beyond 1.2 * max_distance) and too close.
  MapPoint far = point;
  far.position.z() = 7.3;
  EXPECT_FALSE(ProjectIfVisible(far, at_origin, origin, camera, options));
  MapPoint near = point;
  near.position.z() = 0.8 * point.min_distance * 0.99;
  EXPECT_FALSE(ProjectIfVisible(near, at_origin, origin, camera, options));
  // Seen from the side of its normal (cos < 0.5) and out of the image.
  MapPoint oblique = point;
  oblique.normal = Eigen::Vector3d(1, 0, 0.5).normalized();
  EXPECT_FALSE(ProjectIfVisible(oblique, at_origin, origin, camera, options));
  MapPoint aside = point;
  aside.position = Eigen::Vector3d(5, 0, 5);
  EXPECT_FALSE(ProjectIfVisible(aside, at_origin, origin, camera, options));
  // Unknown depth range: no range test, octave 0.
  MapPoint unknown = far;
  unknown.max_distance = unknown.min_distance = 0;
  ASSERT_TRUE(ProjectIfVisible(unknown, at_origin, origin, camera, options));
  EXPECT_EQ(ProjectIfVisible(unknown, at_origin, origin, camera, options)->octave, 0);
}

TEST(ProjectionTest, PredictOctave) {
  const TrackingCamera camera(test::TestCamera(), test::TestScaleFactors());
  EXPECT_EQ(camera.PredictOctave(10, 10), 0);
  EXPECT_EQ(camera.PredictOctave(10, 20), 0);  // Clamped.
  EXPECT_EQ(camera.PredictOctave(10, 10 / 1.2 / 1.2 - 1e-6), 3);
  EXPECT_EQ(camera.PredictOctave(10, 1e-3), 7);
  EXPECT_EQ(camera.PredictOctave(0, 5), 0);
}

TEST(ProjectionTest, DistortedCameraBoundsCoverUndistortedImage) {
  Camera camera = test::TestCamera();
  camera.k1 = -0.1;
  const TrackingCamera tc(camera, test::TestScaleFactors());
  const Eigen::Vector2d corner = camera.ImageToUndistorted({0, 0});
  EXPECT_LT(corner.x(), 0);  // Barrel distortion: corners move outwards.
  EXPECT_TRUE(tc.InImage(corner.x() + 1, corner.y() + 1));
  EXPECT_FALSE(tc.InImage(corner.x() - 50, 240));
  // A distortion that folds over inside the image (no undistortion of the
  // corners): the bounds come from the border that has one, and stay sane.
  camera.k1 = -0.3;
  const TrackingCamera folded(camera, test::TestScaleFactors());
  EXPECT_TRUE(folded.InImage(320, 240));
  EXPECT_FALSE(folded.InImage(-640, 240));
  EXPECT_FALSE(folded.InImage(1280, 240));
  EXPECT_FALSE(folded.InImage(320, 1000));
}

TEST(ScaleMotionTest, PowersOfASmallMotion) {
  const Rigid3d m(Eigen::Quaterniond(Eigen::AngleAxisd(0.01, Eigen::Vector3d(0, 1, 0))),
                  Eigen::Vector3d(0.02, 0, 0.01));
  const Rigid3d twice = ScaleMotion(m, 2);
  const Rigid3d composed = m * m;
  EXPECT_LT(RotationAngleDeg(twice.rotation, composed.rotation), 1e-9);
  EXPECT_LT((twice.translation - composed.translation).norm(), 1e-3 * m.translation.norm());
  const Rigid3d half = ScaleMotion(m, 0.5);
  EXPECT_LT(((half * half).translation - m.translation).norm(),
            1e-3 * m.translation.norm());
  EXPECT_LT(RotationAngleDeg((half * half).rotation, m.rotation), 1e-9);
  EXPECT_EQ(ScaleMotion(m, 1).translation, m.translation);
}

}  // namespace
}  // namespace slamdb
