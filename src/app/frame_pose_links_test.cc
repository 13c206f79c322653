#include "app/frame_pose_links.h"

#include <gtest/gtest.h>

#include <map>

namespace slamdb {
namespace {

Rigid3d Pose(double angle, double x, double y, double z) {
  return Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d(0.2, 1, 0.3).normalized())),
                 Eigen::Vector3d(x, y, z));
}

void ExpectPoseNear(const Rigid3d& a, const Rigid3d& b) {
  EXPECT_LT((a.translation - b.translation).norm(), 1e-12);
  EXPECT_LT(a.rotation.angularDistance(b.rotation), 1e-12);
}

std::map<frame_t, Rigid3d> Final(const FramePoseLinks& links) {
  std::map<frame_t, Rigid3d> out;
  for (const auto& [id, pose] : links.FinalPoses()) out[id] = pose;
  return out;
}

TEST(FramePoseLinksTest, AFrameFollowsItsKeyframeAfterBundleAdjustment) {
  FramePoseLinks links(/*chain_culled_keyframes=*/true);
  const Rigid3d kf = Pose(0.1, 0, 0, 0);
  const Rigid3d frame = Pose(0.2, 0.1, 0, 0.05);
  links.SetKeyframePose(10, 1, kf);
  links.AddFrameLink(12, 10, frame * kf.Inverse());
  // Bundle adjustment moves the keyframe: the frame moves with it.
  const Rigid3d moved = Pose(0.15, 0.3, -0.2, 0.1);
  links.SetKeyframePose(10, 1, moved);
  const auto final_poses = Final(links);
  ASSERT_EQ(final_poses.count(12), 1u);
  ExpectPoseNear(final_poses.at(12), frame * kf.Inverse() * moved);
  EXPECT_EQ(final_poses.count(10), 0u);  // A live keyframe's row is its own.
  ExpectPoseNear(*links.KeyframePose(10), moved);
}

TEST(FramePoseLinksTest, WithoutFollowingEveryMoveFramesFollowOnlyCorrections) {
  FramePoseLinks links(/*chain_culled_keyframes=*/true, /*follow_every_move=*/false);
  const Rigid3d kf = Pose(0.1, 0, 0, 0), other = Pose(0.0, 1, 0, 0);
  const Rigid3d frame = Pose(0.2, 0.1, 0, 0.05), culled = Pose(0.05, 0.9, 0, 0);
  links.SetKeyframePose(10, 1, kf);
  links.SetKeyframePose(20, 1, other);
  links.SetKeyframePose(21, 1, culled);
  links.AddFrameLink(12, 10, frame * kf.Inverse());
  links.EraseKeyframe(21);  // Follows keyframe 20 from now on.
  // Local BA moves both survivors: the frame and the culled keyframe stay.
  const Rigid3d kf_local = Pose(0.12, 0.05, 0.02, 0), other_local = Pose(0.01, 1.1, 0, 0);
  links.SetKeyframePose(10, 1, kf_local);
  links.SetKeyframePose(20, 1, other_local);
  auto final_poses = Final(links);
  ExpectPoseNear(final_poses.at(12), frame);
  ExpectPoseNear(final_poses.at(21), culled);
  // A loop correction moves them with their keyframes.
  const Rigid3d kf_corrected = Pose(0.3, 0.4, -0.1, 0.2);
  const Rigid3d other_corrected = Pose(0.25, 1.3, 0.2, 0.1);
  links.SetKeyframePose(10, 1, kf_corrected, FramePoseLinks::Move::kCorrection);
  links.SetKeyframePose(20, 1, other_corrected, FramePoseLinks::Move::kCorrection);
  final_poses = Final(links);
  ExpectPoseNear(final_poses.at(12), frame * kf_local.Inverse() * kf_corrected);
  ExpectPoseNear(final_poses.at(21), culled * other_local.Inverse() * other_corrected);
  // Following every move (the default), the local move counts too.
  FramePoseLinks every(/*chain_culled_keyframes=*/true);
  every.SetKeyframePose(10, 1, kf);
  every.AddFrameLink(12, 10, frame * kf.Inverse());
  every.SetKeyframePose(10, 1, kf_local);
  ExpectPoseNear(Final(every).at(12), frame * kf.Inverse() * kf_local);
}

TEST(FramePoseLinksTest, CulledKeyframesFollowTheNearestSurvivorOfTheirMap) {
  FramePoseLinks links(/*chain_culled_keyframes=*/true);
  const Rigid3d a = Pose(0.0, 0, 0, 0), b = Pose(0.1, 1, 0, 0), c = Pose(0.2, 2, 0, 0);
  links.SetKeyframePose(0, 1, a);
  links.SetKeyframePose(5, 1, b);
  links.SetKeyframePose(9, 1, c);
  links.SetKeyframePose(6, 2, Pose(0.3, 5, 5, 5));  // Nearer, in another map.
  const Rigid3d frame = Pose(0.12, 1.1, 0, 0);
  links.AddFrameLink(7, 5, frame * b.Inverse());
  links.EraseKeyframe(5);  // Nearest survivor of map 1: keyframe 9 (4 < 5).
  links.EraseKeyframe(9);  // Then keyframe 0.
  const Rigid3d a_moved = Pose(0.05, 0.5, 0.5, 0);
  links.SetKeyframePose(0, 1, a_moved);
  const auto final_poses = Final(links);
  // Keyframe 5 relative to 9, 9 relative to 0, 0 where BA put it.
  const Rigid3d c_final = c * a.Inverse() * a_moved;
  const Rigid3d b_final = b * c.Inverse() * c_final;
  ExpectPoseNear(final_poses.at(9), c_final);
  ExpectPoseNear(final_poses.at(5), b_final);
  ExpectPoseNear(final_poses.at(7), frame * b.Inverse() * b_final);
}

TEST(FramePoseLinksTest, TheLastKeyframeOfAMapKeepsItsPoseWhenCulled) {
  FramePoseLinks links(/*chain_culled_keyframes=*/true);
  const Rigid3d kf = Pose(0.3, 1, 2, 3);
  links.SetKeyframePose(4, 1, kf);
  links.SetKeyframePose(8, 2, Pose(0.1, 0, 0, 0));
  links.EraseKeyframe(4);
  const auto final_poses = Final(links);
  EXPECT_EQ(final_poses.count(4), 0u);
  ExpectPoseNear(*links.KeyframePose(4), kf);
  // Links to keyframes never seen are left out.
  links.AddFrameLink(20, 99, Rigid3d());
  EXPECT_EQ(Final(links).count(20), 0u);
}

TEST(FramePoseLinksTest, WithoutChainingCulledKeyframesKeepTheirLastPose) {
  FramePoseLinks links(/*chain_culled_keyframes=*/false);
  const Rigid3d a = Pose(0.0, 0, 0, 0), b = Pose(0.1, 1, 0, 0);
  links.SetKeyframePose(0, 1, a);
  links.SetKeyframePose(5, 1, b);
  const Rigid3d frame = Pose(0.12, 1.1, 0, 0);
  links.AddFrameLink(7, 5, frame * b.Inverse());
  links.EraseKeyframe(5);
  links.SetKeyframePose(0, 1, Pose(0.05, 0.5, 0.5, 0));
  const auto final_poses = Final(links);
  EXPECT_EQ(final_poses.count(5), 0u);
  ExpectPoseNear(final_poses.at(7), frame);
}

TEST(FramePoseLinksTest, FramesOfAMergedMapMoveWithItsSimilarity) {
  FramePoseLinks links(/*chain_culled_keyframes=*/true);
  const Rigid3d kf = Pose(0.1, 0.2, 0, 1);
  const Rigid3d frame = Pose(0.3, 0.1, 0.05, 1.1);
  const Rigid3d other = Pose(-0.2, 1, 2, 3);
  links.SetKeyframePose(10, 1, kf);
  links.SetKeyframePose(20, 2, other);
  links.AddFrameLink(12, 10, frame * kf.Inverse());
  links.AddFrameLink(22, 20, Pose(0.1, 0.1, 0, 0));
  Sim3d s;
  s.scale = 2.5;
  s.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()));
  s.translation = Eigen::Vector3d(1, -2, 0.5);
  links.MergeMap(1, 2, s);
  ExpectPoseNear(*links.KeyframePose(10), MovePose(kf, s));
  ExpectPoseNear(*links.KeyframePose(20), other);  // Of the surviving map.
  // The frame is where the merged map's world puts it: a world point seen at
  // x in the old frame is seen at s * x in the new one.
  const auto final_poses = Final(links);
  const Eigen::Vector3d world(0.3, -0.4, 2.0);
  const Eigen::Vector3d seen = frame * world;
  EXPECT_LT((final_poses.at(12) * (s * world) - s.scale * seen).norm(), 1e-9);
  ExpectPoseNear(final_poses.at(22), Pose(0.1, 0.1, 0, 0) * other);
  // A link added in the survivor's units after the move is not scaled by a
  // later merge of another map.
  links.AddFrameLink(14, 10, Pose(0.1, 0.2, 0, 0), 2);
  links.MergeMap(1, 2, s);
  bool found = false;
  for (const auto& [id, pose] : links.FinalPoses()) {
    if (id != 14) continue;
    found = true;
    ExpectPoseNear(pose, Pose(0.1, 0.2, 0, 0) * MovePose(kf, s));
  }
  EXPECT_TRUE(found);
  // Culled keyframes of the moved map now chain to survivors of the new one.
  links.EraseKeyframe(10);
  EXPECT_EQ(Final(links).count(10), 1u);
}

}  // namespace
}  // namespace slamdb
