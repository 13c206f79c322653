#include "tracking/keyframe_decision.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

#include "tracking/tracking_test_util.h"

namespace slamdb {
namespace {

KeyframeDecisionInput Input() {
  KeyframeDecisionInput in;
  in.frame_id = 100;
  in.last_keyframe_id = 95;
  in.num_keyframes_in_map = 10;
  in.num_inliers = 80;
  in.reference_tracked_points = 100;
  in.mapping_idle = true;
  return in;
}

TEST(KeyframeDecisionTest, MonocularRules) {
  // ORB-SLAM's: a frame close to lost waits for an idle mapper too.
  const KeyframeDecisionOptions options = [] {
    KeyframeDecisionOptions o;
    o.critical_inliers = 0;
    return o;
  }();
  EXPECT_TRUE(NeedNewKeyframe(Input(), options));
  // Tracking as well as the reference: no keyframe.
  KeyframeDecisionInput in = Input();
  in.num_inliers = 95;
  EXPECT_FALSE(NeedNewKeyframe(in, options));
  // Too few inliers to be useful.
  in = Input();
  in.num_inliers = 15;
  EXPECT_FALSE(NeedNewKeyframe(in, options));
  // Mapping busy: only once max_frames passed.
  in = Input();
  in.mapping_idle = false;
  EXPECT_FALSE(NeedNewKeyframe(in, options));
  in.last_keyframe_id = in.frame_id - options.max_frames;
  EXPECT_TRUE(NeedNewKeyframe(in, options));
  // min_frames holds back even an idle mapper.
  KeyframeDecisionOptions slow = options;
  slow.min_frames = 10;
  EXPECT_FALSE(NeedNewKeyframe(Input(), slow));
  // Right after a relocalization in a big map: none.
  in = Input();
  in.last_relocalization_id = 90;
  in.num_keyframes_in_map = 40;
  EXPECT_FALSE(NeedNewKeyframe(in, options));
  in.num_keyframes_in_map = 20;
  EXPECT_TRUE(NeedNewKeyframe(in, options));
  // Weak tracking (from the predicted pose) waives the reference ratio, not
  // the minimum of inliers nor the timing.
  in = Input();
  in.num_inliers = 20;
  in.reference_tracked_points = 20;
  EXPECT_FALSE(NeedNewKeyframe(in, options));
  in.weak_tracking = true;
  EXPECT_TRUE(NeedNewKeyframe(in, options));
  in.num_inliers = 15;
  EXPECT_FALSE(NeedNewKeyframe(in, options));
  in.num_inliers = 20;
  in.mapping_idle = false;
  EXPECT_FALSE(NeedNewKeyframe(in, options));
}

TEST(KeyframeDecisionTest, ACriticalFrameIsAKeyframeWhileMappingIsBusy) {
  KeyframeDecisionOptions options;
  EXPECT_EQ(options.critical_inliers, 50);
  KeyframeDecisionInput in = Input();  // 80 of the reference's 100 points.
  in.mapping_idle = false;
  EXPECT_FALSE(NeedNewKeyframe(in, options));
  in.num_inliers = 49;
  EXPECT_TRUE(NeedNewKeyframe(in, options));
  // Not below the minimum of inliers, and not without the rule.
  in.num_inliers = 15;
  EXPECT_FALSE(NeedNewKeyframe(in, options));
  in.num_inliers = 49;
  options.critical_inliers = 0;
  EXPECT_FALSE(NeedNewKeyframe(in, options));
  // min_frames still holds.
  options.critical_inliers = 50;
  options.min_frames = 10;
  EXPECT_FALSE(NeedNewKeyframe(in, options));
}

TEST(KeyframeDecisionTest, AFrameThatOnlyTurnedWaitsUntilTrackingGetsWeak) {
  KeyframeDecisionOptions options;
  EXPECT_EQ(options.min_baseline_depth_ratio, 0.02);  // ORB-SLAM: no such test.
  KeyframeDecisionInput in = Input();  // 80 of the reference's 100 points.
  in.baseline_depth_ratio = 0.5 * options.min_baseline_depth_ratio;
  EXPECT_FALSE(NeedNewKeyframe(in, options));
  // Moved far enough: the ORB-SLAM rules alone.
  in.baseline_depth_ratio = options.min_baseline_depth_ratio;
  EXPECT_TRUE(NeedNewKeyframe(in, options));
  // Unknown (no depths): no such test.
  in.baseline_depth_ratio = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(NeedNewKeyframe(in, options));
  // Tracking got weak: a keyframe, moved or not.
  in = Input();
  in.baseline_depth_ratio = 0;
  in.num_inliers = static_cast<int>(options.weak_ratio * in.reference_tracked_points) - 1;
  EXPECT_TRUE(NeedNewKeyframe(in, options));
  in.num_inliers = static_cast<int>(options.weak_ratio * in.reference_tracked_points);
  EXPECT_FALSE(NeedNewKeyframe(in, options));
  in.weak_tracking = true;
  EXPECT_TRUE(NeedNewKeyframe(in, options));
  // A young map is not held back.
  in = Input();
  in.baseline_depth_ratio = 0;
  in.young_map = true;
  EXPECT_TRUE(NeedNewKeyframe(in, options));
  // 0 turns the test off.
  KeyframeDecisionOptions orb = options;
  orb.min_baseline_depth_ratio = 0;
  in = Input();
  in.baseline_depth_ratio = 0;
  EXPECT_TRUE(NeedNewKeyframe(in, orb));
}

TEST(KeyframeDecisionTest, ADegradedFrameIsNoKeyframe) {
  const KeyframeDecisionOptions options;
  EXPECT_EQ(options.min_keypoint_share, 0.9);  // ORB-SLAM: no such test.
  KeyframeDecisionInput in = Input();
  in.keypoint_share = 0.85;  // blur:221:45:6 on vamr_desk: 1,270 of 1,500.
  in.num_inliers = options.degraded_max_inliers;
  in.reference_tracked_points = 400;
  EXPECT_FALSE(NeedNewKeyframe(in, options));
  // Weak tracking does not override it: the points would be the blur's.
  in.weak_tracking = true;
  EXPECT_FALSE(NeedNewKeyframe(in, options));
  // Close to lost: a keyframe from the degraded frame rather than a loss.
  in.num_inliers = options.degraded_max_inliers - 1;
  EXPECT_TRUE(NeedNewKeyframe(in, options));
  in.num_inliers = options.degraded_max_inliers;
  in.keypoint_share = options.min_keypoint_share;
  EXPECT_TRUE(NeedNewKeyframe(in, options));
  // More keypoints than the reference: no test.
  in.keypoint_share = 1.3;
  EXPECT_TRUE(NeedNewKeyframe(in, options));
  // A young map must grow to be kept.
  in.keypoint_share = 0.5;
  in.young_map = true;
  EXPECT_TRUE(NeedNewKeyframe(in, options));
  // 0 turns the test off.
  KeyframeDecisionOptions orb = options;
  orb.min_keypoint_share = 0;
  in.young_map = false;
  EXPECT_TRUE(NeedNewKeyframe(in, orb));
}

TEST(KeyframeDecisionTest, BaselineDepthRatioOfTheFrameAgainstItsReference) {
  const test::SyntheticWorld world = test::MakeWorld(500);
  std::vector<test::SyntheticFrame> frames;
  for (int k = 0; k < 2; ++k) {
    frames.push_back(test::RenderFrame(world, test::LookingForward({0.3 * k, 0, 0}), k, k));
  }
  const Map map = test::GroundTruthMap(world, frames);
  const Keyframe& reference = map.keyframe(0);
  const Keyframe& moved = map.keyframe(1);
  std::vector<double> depths;
  for (point3d_t id : moved.point_ids) {
    if (id != kInvalidPoint3dId) depths.push_back((moved.cam_from_world * map.point(id).position).z());
  }
  ASSERT_FALSE(depths.empty());
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  const double median = depths[depths.size() / 2];
  EXPECT_NEAR(BaselineDepthRatio(map, moved.cam_from_world, moved.point_ids, reference),
              0.3 / median, 1e-9);
  EXPECT_EQ(BaselineDepthRatio(map, reference.cam_from_world, reference.point_ids, reference), 0);
  EXPECT_EQ(BaselineDepthRatio(map, moved.cam_from_world, {kInvalidPoint3dId}, reference),
            std::numeric_limits<double>::infinity());
}

TEST(KeyframeDecisionTest, CountTrackedPoints) {
  const test::SyntheticWorld world = test::MakeWorld(500);
  std::vector<test::SyntheticFrame> frames;
  for (int k = 0; k < 3; ++k) {
    frames.push_back(test::RenderFrame(world, test::LookingForward({0.5 * k, 0, 0}), k, k));
  }
  const Map map = test::GroundTruthMap(world, frames);
  const Keyframe& kf = map.keyframe(0);
  int seen_by_all = 0;
  for (point3d_t id : kf.point_ids) {
    seen_by_all += id != kInvalidPoint3dId && map.point(id).observations.size() == 3;
  }
  EXPECT_EQ(CountTrackedPoints(map, kf, 1), kf.NumTrackedPoints());
  EXPECT_EQ(CountTrackedPoints(map, kf, 3), seen_by_all);
  EXPECT_LT(seen_by_all, kf.NumTrackedPoints());
  EXPECT_EQ(CountTrackedPoints(map, kf, 4, /*extra_observations=*/1), seen_by_all);
}

}  // namespace
}  // namespace slamdb
