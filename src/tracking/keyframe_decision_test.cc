#include "tracking/keyframe_decision.h"

#include <gtest/gtest.h>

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
  const KeyframeDecisionOptions options;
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
