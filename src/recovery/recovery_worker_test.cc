#include "recovery/recovery_worker.h"

#include <gtest/gtest.h>

#include <memory>

namespace slamdb {
namespace {

// Keyframe 10 at the origin looking down +z, observing 100 points at depth
// 2 (each seen by a second keyframe, 40, far off, so they count as
// tracked); a recovered frame 20 matched to 60 of them.
class NovelRecoveredFrameTest : public ::testing::Test {
 protected:
  NovelRecoveredFrameTest() : map_(0) {
    for (frame_t id : {frame_t{10}, frame_t{40}}) {
      Keyframe kf;
      kf.frame_id = id;
      auto features = std::make_shared<FrameFeatures>();
      features->keypoints.resize(100);
      features->descriptors.assign(100 * kDescriptorBytes, 0);
      kf.features = features;
      kf.point_ids.assign(100, kInvalidPoint3dId);
      map_.AddKeyframe(kf);
    }
    for (int i = 0; i < 100; ++i) {
      MapPoint p;
      p.id = 1000 + i;
      p.position = Eigen::Vector3d(0.01 * (i % 10) - 0.05, 0.01 * (i / 10) - 0.05, 2.0);
      map_.AddPoint(p);
      map_.AddObservation(p.id, 10, i);
      map_.AddObservation(p.id, 40, i);
    }
    options_.expected_keypoints = 1000;
    query_.frame_id = 20;
    query_.num_keypoints = 1000;
    query_.num_inliers = 60;
    query_.best_keyframe = 10;
    for (int i = 0; i < 60; ++i) query_.point_ids.push_back(1000 + i);
    // Moved 0.1 sideways: 5% of the 2.0 depth.
    query_.cam_from_world.translation = Eigen::Vector3d(-0.1, 0, 0);
  }

  Map map_;
  RecoveryOptions options_;
  NovelFrameQuery query_;
};

TEST_F(NovelRecoveredFrameTest, AFrameThatMovedAndSeesFewerPointsIsNovel) {
  EXPECT_TRUE(IsNovelRecoveredFrame(options_, map_, query_));
}

TEST_F(NovelRecoveredFrameTest, ADegradedFrameIsNot) {
  query_.num_keypoints = 790;  // Under 0.8 of the 1000 expected.
  EXPECT_FALSE(IsNovelRecoveredFrame(options_, map_, query_));
  options_.keyframe_min_keypoint_share = 0;
  EXPECT_TRUE(IsNovelRecoveredFrame(options_, map_, query_));
}

TEST_F(NovelRecoveredFrameTest, AFrameThatHardlyMovedIsNot) {
  query_.cam_from_world.translation = Eigen::Vector3d(-0.03, 0, 0);  // 1.5%.
  EXPECT_FALSE(IsNovelRecoveredFrame(options_, map_, query_));
  options_.keyframe_min_baseline_depth_ratio = 0.01;
  EXPECT_TRUE(IsNovelRecoveredFrame(options_, map_, query_));
}

TEST_F(NovelRecoveredFrameTest, AFrameThatSeesWhatItsKeyframeSeesOrIsNearAKeyframeIsNot) {
  query_.num_inliers = 95;  // Not under 0.9 of the keyframe's 100.
  EXPECT_FALSE(IsNovelRecoveredFrame(options_, map_, query_));
  query_.num_inliers = 60;
  query_.frame_id = 13;  // 3 frames from keyframe 10, under the gap of 5.
  EXPECT_FALSE(IsNovelRecoveredFrame(options_, map_, query_));
  query_.frame_id = 20;
  query_.best_keyframe = 11;  // Not in the map.
  EXPECT_FALSE(IsNovelRecoveredFrame(options_, map_, query_));
}

}  // namespace
}  // namespace slamdb
