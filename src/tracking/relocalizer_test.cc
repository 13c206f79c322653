#include "tracking/relocalizer.h"

#include <gtest/gtest.h>

#include "place/shipped_vocabulary.h"
#include "tracking/tracking_test_util.h"

namespace slamdb {
namespace {

class RelocalizerTest : public ::testing::Test {
 protected:
  RelocalizerTest()
      : world_(test::MakeWorld(2500)),
        camera_(test::TestCamera(), test::TestScaleFactors()) {
    std::vector<test::SyntheticFrame> keyframes;
    for (int k = 0; k < 4; ++k) {
      keyframes.push_back(test::RenderFrame(
          world_, test::LookingForward({0.3 * k, 0, 0.1 * k}, -3.0 * k), 10 * k, k));
    }
    map_ = std::make_shared<const Map>(test::GroundTruthMap(world_, keyframes));
  }

  // Relocalizes a new view of the mapped scene (a prior far away, which
  // must not matter) and checks the pose against the truth.
  RelocalizationResult RelocalizeKnownView(const RelocalizerOptions& options,
                                           TrackedFrame* frame) {
    Relocalizer relocalizer{options};
    const Rigid3d truth = test::LookingForward({0.5, 0.1, 0.1}, -4.0);
    *frame = TrackedFrame::FromFrame(test::RenderFrame(world_, truth, 99, 9.9).frame);
    const RelocalizationResult result = relocalizer.Relocalize(
        map_, camera_, LocalMapOptions(), PoseOptimizationOptions(),
        test::LookingForward({5, 0, 0}), frame);
    EXPECT_TRUE(result.success);
    EXPECT_LT((frame->cam_from_world.Inverse().translation -
               truth.Inverse().translation).norm(), 0.005);
    EXPECT_LT(RotationAngleDeg(frame->cam_from_world.rotation, truth.rotation), 0.05);
    return result;
  }

  // Views of nothing the map knows: no relocalization, no matches left.
  void ExpectGarbageFails(const RelocalizerOptions& options) {
    Relocalizer relocalizer{options};
    for (frame_t id = 100; id < 103; ++id) {
      TrackedFrame frame = TrackedFrame::FromFrame(test::GarbageFrame(id, 0).frame);
      const RelocalizationResult result = relocalizer.Relocalize(
          map_, camera_, LocalMapOptions(), PoseOptimizationOptions(), std::nullopt,
          &frame);
      EXPECT_FALSE(result.success);
      EXPECT_EQ(frame.NumMatches(), 0);
    }
  }

  test::SyntheticWorld world_;
  TrackingCamera camera_;
  MapSnapshot map_;
};

TEST_F(RelocalizerTest, RelocalizesAKnownView) {
  TrackedFrame frame;
  const RelocalizationResult result = RelocalizeKnownView(RelocalizerOptions(), &frame);
  ASSERT_TRUE(result.success);
  EXPECT_GE(result.num_matches, 100);
  EXPECT_GE(result.num_inliers, 400);
  ASSERT_TRUE(result.pnp_cam_from_world.has_value());
  EXPECT_EQ(frame.NumMatches(), result.num_inliers);
  EXPECT_NE(result.local_map.best_keyframe, kInvalidFrameId);
}

TEST_F(RelocalizerTest, GarbageFails) { ExpectGarbageFails(RelocalizerOptions()); }

TEST_F(RelocalizerTest, CacheFollowsTheSnapshot) {
  Relocalizer relocalizer{RelocalizerOptions()};
  const test::SyntheticFrame f =
      test::RenderFrame(world_, test::LookingForward({0.3, 0, 0.1}, -3.0), 99, 9.9);
  TrackedFrame frame = TrackedFrame::FromFrame(f.frame);
  ASSERT_TRUE(relocalizer
                  .Relocalize(map_, camera_, LocalMapOptions(),
                              PoseOptimizationOptions(), std::nullopt, &frame)
                  .success);
  // A new snapshot without points: nothing to relocalize against.
  auto empty = std::make_shared<const Map>(map_->id());
  frame = TrackedFrame::FromFrame(f.frame);
  const RelocalizationResult result = relocalizer.Relocalize(
      empty, camera_, LocalMapOptions(), PoseOptimizationOptions(), std::nullopt,
      &frame);
  EXPECT_FALSE(result.success);
  EXPECT_EQ(result.num_matches, 0);
}

RelocalizerOptions WithPlaceRecognition() {
  RelocalizerOptions options;
  options.vocabulary = std::shared_ptr<const Vocabulary>(
      &ShippedVocabulary(), [](const Vocabulary*) {});
  return options;
}

TEST_F(RelocalizerTest, RelocalizesAKnownViewThroughPlaceRecognition) {
  TrackedFrame frame;
  const RelocalizationResult result = RelocalizeKnownView(WithPlaceRecognition(), &frame);
  ASSERT_TRUE(result.success);
  EXPECT_GE(result.num_candidates, 1);
  EXPECT_GE(result.num_matches, 50);
  EXPECT_GE(result.num_inliers, 400);
}

TEST_F(RelocalizerTest, GarbageFailsThroughPlaceRecognition) {
  ExpectGarbageFails(WithPlaceRecognition());
}

// A map of two separate places (the second world 100 m away): a view of
// either is relocalized at its place, matching only the candidates' points.
TEST(RelocalizerPlaceTest, FindsTheRightPlaceInAMapOfTwo) {
  const test::SyntheticWorld a = test::MakeWorld(2000, 1);
  test::SyntheticWorld b = test::MakeWorld(2000, 2);
  test::SyntheticWorld both = a;
  for (auto& p : b.points) p.x() += 100;
  both.points.insert(both.points.end(), b.points.begin(), b.points.end());
  both.descriptors.insert(both.descriptors.end(), b.descriptors.begin(),
                          b.descriptors.end());
  both.angles_deg.insert(both.angles_deg.end(), b.angles_deg.begin(), b.angles_deg.end());
  both.octave_distance.insert(both.octave_distance.end(), b.octave_distance.begin(),
                              b.octave_distance.end());
  std::vector<test::SyntheticFrame> keyframes;
  for (int k = 0; k < 3; ++k) {
    keyframes.push_back(test::RenderFrame(
        both, test::LookingForward({0.3 * k, 0, 0}, 0), 10 * k, k));
    keyframes.push_back(test::RenderFrame(
        both, test::LookingForward({100 + 0.3 * k, 0, 0}, 0), 100 + 10 * k, 10 + k));
  }
  const MapSnapshot map = std::make_shared<const Map>(test::GroundTruthMap(both, keyframes));
  const TrackingCamera camera(test::TestCamera(), test::TestScaleFactors());
  Relocalizer relocalizer{WithPlaceRecognition()};
  for (double x : {0.4, 100.4}) {
    const Rigid3d truth = test::LookingForward({x, 0.05, 0.1}, 2.0);
    TrackedFrame frame =
        TrackedFrame::FromFrame(test::RenderFrame(both, truth, 999, 99).frame);
    const RelocalizationResult result = relocalizer.Relocalize(
        map, camera, LocalMapOptions(), PoseOptimizationOptions(), std::nullopt, &frame);
    ASSERT_TRUE(result.success) << x;
    EXPECT_LT((frame.cam_from_world.Inverse().translation -
               truth.Inverse().translation).norm(), 0.01) << x;
    // The best local keyframe is one of that place's.
    EXPECT_EQ(result.local_map.best_keyframe >= 100, x > 50) << x;
  }
}

}  // namespace
}  // namespace slamdb
