#include "mapping/loop_detection.h"

#include "mapping/loop_correction.h"
#include "mapping/map_editor.h"
#include "mapping/map_merge.h"
#include "mapping/sim3_check.h"
#include "mapping/place_recognition_worker.h"

#include <gtest/gtest.h>

#include <random>
#include <set>
#include <unordered_map>

#include "place/shipped_vocabulary.h"

namespace slamdb {
namespace {

// Two places 50 m apart, each 1,200 random points with random descriptors;
// keyframes see a place from around its centre, looking along +z.
class LoopDetectionTest : public ::testing::Test {
 protected:
  LoopDetectionTest() : map_(0) {
    camera_.width = 640;
    camera_.height = 480;
    camera_.fx = camera_.fy = 500;
    camera_.cx = 320;
    camera_.cy = 240;
    context_ = MappingContext::Create(camera_, {1.0, 1.2, 1.44, 1.728});
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> ux(-4, 4), uz(4, 10), angle(0, 360);
    for (int place = 0; place < 2; ++place) {
      for (int i = 0; i < 1200; ++i) {
        Eigen::Vector3d p(ux(rng) + 50.0 * place, ux(rng) * 0.7, uz(rng));
        points_.push_back(p);
        Descriptor d;
        for (auto& b : d) b = static_cast<uint8_t>(rng());
        descriptors_.push_back(d);
        angles_.push_back(static_cast<float>(angle(rng)));
      }
    }
  }

  static Rigid3d PoseAt(double x, double yaw_deg) {
    const Eigen::Quaterniond r(Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitY()));
    return Rigid3d(r, Eigen::Vector3d(x, 0, 0)).Inverse();  // cam_from_world
  }

  // Adds keyframe `id` seeing `place` from true pose `truth`; its map points
  // are `point_id_base + world index`, created at `drift * X` (an existing
  // point is reused), and its map pose is consistent with them.
  void AddKeyframe(frame_t id, int place, const Rigid3d& truth, point3d_t point_id_base,
                   const Sim3d& drift = Sim3d(), Map* target = nullptr) {
    Map& map = target != nullptr ? *target : map_;
    Sim3d scale_only;
    scale_only.scale = drift.scale;
    const Sim3d pose = scale_only * Sim3d::FromRigid(truth) * drift.Inverse();
    Keyframe kf;
    kf.frame_id = id;
    kf.timestamp = static_cast<double>(id);
    kf.cam_from_world = Rigid3d(pose.rotation, pose.translation);
    auto features = std::make_shared<FrameFeatures>();
    std::mt19937 rng(static_cast<uint32_t>(id));
    for (int i = 1200 * place; i < 1200 * (place + 1); ++i) {
      const Eigen::Vector3d c = truth * points_[i];
      if (c.z() < 1) continue;
      const Eigen::Vector2d px(500 * c.x() / c.z() + 320, 500 * c.y() / c.z() + 240);
      if (px.x() < 0 || px.x() >= 640 || px.y() < 0 || px.y() >= 480) continue;
      Keypoint kp;
      kp.u = kp.raw_u = static_cast<float>(px.x());
      kp.v = kp.raw_v = static_cast<float>(px.y());
      kp.angle_deg = angles_[i];
      kp.octave = 0;
      Descriptor d = descriptors_[i];
      d[rng() % kDescriptorBytes] ^= uint8_t(1u << (rng() % 8));
      features->keypoints.push_back(kp);
      features->descriptors.insert(features->descriptors.end(), d.begin(), d.end());
      const point3d_t pid = point_id_base + i;
      if (!map.HasPoint(pid)) {
        MapPoint point;
        point.id = pid;
        point.position = drift * points_[i];
        point.descriptor = descriptors_[i];
        // Seen at octave 0 from here (ORB-SLAM's distance range and normal).
        const Eigen::Vector3d ray = point.position - kf.Center();
        point.normal = ray.normalized();
        point.max_distance = ray.norm();
        point.min_distance = point.max_distance / context_.scale_factors.back();
        map.AddPoint(point);
      }
      kf.point_ids.push_back(pid);
    }
    kf.features = features;
    map.AddKeyframe(kf);
  }

  Camera camera_;
  MappingContext context_;
  Map map_;
  std::vector<Eigen::Vector3d> points_;
  std::vector<Descriptor> descriptors_;
  std::vector<float> angles_;
};

std::shared_ptr<const Vocabulary> Shipped() {
  return std::shared_ptr<const Vocabulary>(&ShippedVocabulary(), [](const Vocabulary*) {});
}

TEST_F(LoopDetectionTest, ARevisitWithDriftedPointsIsALoopWithThatDrift) {
  LoopDetector detector(LoopDetectionOptions(), Shipped(), context_);
  frame_t id = 0;
  // Place 0, then a long way at place 1, in one map.
  for (int k = 0; k < 5; ++k) {
    AddKeyframe(id, 0, PoseAt(0.2 * k, 2.0 * k), 0);
    EXPECT_FALSE(detector.Process(map_, id++));
  }
  for (int k = 0; k < 12; ++k) {
    AddKeyframe(id, 1, PoseAt(50 + 0.2 * k, -2.0 * k), 0);
    EXPECT_FALSE(detector.Process(map_, id++));
  }
  // Back at place 0 with new points 10% larger and 0.3 m off: the map has
  // drifted; four keyframes in a row see the old keyframes' place.
  Sim3d drift;
  drift.scale = 1.1;
  drift.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()));
  drift.translation = Eigen::Vector3d(0.3, 0.0, -0.2);
  std::optional<DetectedLoop> loop;
  int keyframes_back = 0;
  for (int k = 0; k < 6 && !loop; ++k, ++keyframes_back) {
    AddKeyframe(id, 0, PoseAt(0.1 + 0.2 * k, 1.0 + 2.0 * k), 100000, drift);
    loop = detector.Process(map_, id++);
  }
  ASSERT_TRUE(loop.has_value());
  // Consistency: candidates of three keyframes before must agree (the first
  // keyframe back has no neighbour to compare scores with, the second only a
  // very similar one, so candidates come from the third; measured: the
  // sixth closes the loop).
  EXPECT_GE(keyframes_back, 4);
  EXPECT_LE(keyframes_back, 6);
  EXPECT_LT(loop->loop_keyframe_id, 5);
  EXPECT_GE(loop->num_inliers, 100);
  EXPECT_NEAR(loop->drift.scale, 1.1, 0.01);
  EXPECT_GT(RotationAngleDeg(loop->drift.rotation, Eigen::Quaterniond::Identity()), 1.0);
}

// The drifted revisit, detected, then corrected: the revisiting keyframes
// go back to their true poses and their points onto the old ones.
// A loop with fewer inliers than min_loop_inliers is none: the same revisit
// gives no loop, and it does not stop the search (each keyframe back still
// has consistent candidates, as it would not within min_keyframes_since_loop
// after a loop).
TEST_F(LoopDetectionTest, ALoopTooWeakToCorrectIsNoLoop) {
  LoopDetectionOptions strict;
  strict.min_loop_inliers = 100000;
  LoopDetector detector(strict, Shipped(), context_);
  LoopDetector plain(LoopDetectionOptions(), Shipped(), context_);
  frame_t id = 0;
  for (int k = 0; k < 5; ++k) {
    AddKeyframe(id, 0, PoseAt(0.2 * k, 2.0 * k), 0);
    detector.Process(map_, id);
    plain.Process(map_, id++);
  }
  for (int k = 0; k < 12; ++k) {
    AddKeyframe(id, 1, PoseAt(50 + 0.2 * k, -2.0 * k), 0);
    detector.Process(map_, id);
    plain.Process(map_, id++);
  }
  Sim3d drift;
  drift.scale = 1.1;
  int plain_loops = 0, later_candidates = 0;
  for (int k = 0; k < 10; ++k) {
    AddKeyframe(id, 0, PoseAt(0.1 + 0.1 * k, 1.0 + 1.0 * k), 100000, drift);
    LoopDetectionStats stats;
    EXPECT_FALSE(detector.Process(map_, id, &stats).has_value()) << id;
    if (plain.Process(map_, id++).has_value()) {
      ++plain_loops;
    } else if (plain_loops > 0) {
      EXPECT_EQ(stats.consistent_candidates > 0, true) << id;  // strict goes on
    }
    if (plain_loops > 0 && stats.consistent_candidates > 0) ++later_candidates;
  }
  EXPECT_EQ(plain_loops, 1);  // The premise: the revisit is a loop.
  EXPECT_GE(later_candidates, 2);
}

TEST_F(LoopDetectionTest, CorrectionPutsTheDriftedSideBackAndMergesItsPoints) {
  LoopDetector detector(LoopDetectionOptions(), Shipped(), context_);
  frame_t id = 0;
  for (int k = 0; k < 5; ++k) {
    AddKeyframe(id, 0, PoseAt(0.2 * k, 2.0 * k), 0);
    detector.Process(map_, id++);
  }
  for (int k = 0; k < 12; ++k) {
    AddKeyframe(id, 1, PoseAt(50 + 0.2 * k, -2.0 * k), 0);
    detector.Process(map_, id++);
  }
  Sim3d drift;
  drift.scale = 1.1;
  drift.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()));
  drift.translation = Eigen::Vector3d(0.3, 0.0, -0.2);
  std::optional<DetectedLoop> loop;
  std::vector<std::pair<frame_t, Rigid3d>> revisits;
  for (int k = 0; k < 6 && !loop; ++k) {
    const Rigid3d truth = PoseAt(0.1 + 0.2 * k, 1.0 + 2.0 * k);
    AddKeyframe(id, 0, truth, 100000, drift);
    revisits.emplace_back(id, truth);
    loop = detector.Process(map_, id++);
  }
  ASSERT_TRUE(loop.has_value());
  const double before = (map_.keyframe(revisits[0].first).Center() -
                         revisits[0].second.Inverse().translation).norm();
  MapEditor editor(&map_, context_.scale_factors);
  const LoopCorrectionReport report = CorrectLoop(*loop, LoopCorrectionOptions(), &editor);
  ASSERT_TRUE(report.corrected);
  EXPECT_EQ(report.moved_keyframes, static_cast<int>(revisits.size()));
  EXPECT_GE(report.merged_points, 100);
  EXPECT_GT(before, 0.2);  // The premise: the revisit is off by the drift.
  for (const auto& [kf, truth] : revisits) {
    EXPECT_LT((map_.keyframe(kf).Center() - truth.Inverse().translation).norm(), 0.02) << kf;
    EXPECT_LT(RotationAngleDeg(map_.keyframe(kf).cam_from_world.rotation, truth.rotation), 0.3)
        << kf;
  }
  // The revisit's points that were not merged are back near their true place.
  int checked = 0;
  for (const auto& [pid, point] : map_.points()) {
    if (pid < 100000) continue;
    EXPECT_LT((point.position - points_[pid - 100000]).norm(), 0.05) << pid;
    ++checked;
  }
  EXPECT_GT(checked, 0);
  const MapDelta delta = editor.Finish();
  EXPECT_EQ(delta.keyframe_poses.size(), map_.NumKeyframes());
}

TEST_F(LoopDetectionTest, NoLoopWithoutARevisitOrWithTooShortARevisit) {
  LoopDetector detector(LoopDetectionOptions(), Shipped(), context_);
  frame_t id = 0;
  LoopDetectionStats stats;
  for (int k = 0; k < 5; ++k) {
    AddKeyframe(id, 0, PoseAt(0.2 * k, 2.0 * k), 0);
    EXPECT_FALSE(detector.Process(map_, id++));
  }
  for (int k = 0; k < 12; ++k) {
    AddKeyframe(id, 1, PoseAt(50 + 0.2 * k, -2.0 * k), 0);
    EXPECT_FALSE(detector.Process(map_, id++, &stats));
    EXPECT_EQ(stats.candidates, 0) << "keyframe " << id - 1;
  }
  // Three keyframes back at place 0 (new points), then on at place 1: the
  // third has candidates, but no earlier keyframe agrees with them.
  for (int k = 0; k < 3; ++k) {
    AddKeyframe(id, 0, PoseAt(0.1 + 0.2 * k, 1.0 + 2.0 * k), 100000);
    EXPECT_FALSE(detector.Process(map_, id++, &stats));
  }
  EXPECT_GE(stats.candidates, 1);
  AddKeyframe(id, 1, PoseAt(52, 0), 0);
  EXPECT_FALSE(detector.Process(map_, id++));
}

// A second map, begun after a loss, sees place 0 again in its own frame
// (scaled, turned, shifted): it is recognized in the first map, and merging
// puts its keyframes where they truly are, in the first map's frame.
TEST_F(LoopDetectionTest, ASecondMapSeeingAnOldPlaceMergesIntoTheFirst) {
  LoopDetector detector(LoopDetectionOptions(), Shipped(), context_);
  frame_t id = 0;
  for (int k = 0; k < 5; ++k) {
    AddKeyframe(id, 0, PoseAt(0.2 * k, 2.0 * k), 0);
    detector.Process(map_, id++);
  }
  for (int k = 0; k < 6; ++k) {
    AddKeyframe(id, 1, PoseAt(50 + 0.2 * k, -2.0 * k), 0);
    detector.Process(map_, id++);
  }
  Sim3d frame_of_second;  // Second map's world = this * true world.
  frame_of_second.scale = 0.4;
  frame_of_second.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitY()));
  frame_of_second.translation = Eigen::Vector3d(2.0, 0.5, -1.0);
  Map second(1);
  std::optional<DetectedMerge> merge;
  std::vector<std::pair<frame_t, Rigid3d>> truths;
  LoopDetectionStats stats;
  for (int k = 0; k < 10 && !merge; ++k) {
    const Rigid3d truth = PoseAt(0.1 + 0.2 * k, 1.0 + 2.0 * k);
    AddKeyframe(id, 0, truth, 100000, frame_of_second, &second);
    truths.emplace_back(id, truth);
    const PlaceRecognitionResult found = detector.Recognize(second, id++, {&map_}, &stats);
    EXPECT_FALSE(found.loop.has_value());
    merge = found.merge;
  }
  ASSERT_TRUE(merge.has_value());
  EXPECT_GE(truths.size(), 5u);  // min_keyframes_to_merge keyframes first.
  EXPECT_EQ(merge->into_map_id, 0);
  EXPECT_LT(merge->match.loop_keyframe_id, 5);
  EXPECT_GE(merge->match.num_inliers, 100);
  EXPECT_NEAR(merge->into_from_from.scale, 1.0 / frame_of_second.scale, 0.02 / 0.4);

  const size_t keyframes_before = map_.NumKeyframes();
  MapEditor editor(&map_, context_.scale_factors);
  const MapMergeReport report = MergeMaps(*merge, second, MapMergeOptions(), &editor);
  ASSERT_TRUE(report.merged);
  EXPECT_EQ(report.moved_keyframes, static_cast<int>(truths.size()));
  EXPECT_EQ(map_.NumKeyframes(), keyframes_before + truths.size());
  EXPECT_GE(report.merged_points, 100);
  for (const auto& [kf, truth] : truths) {
    EXPECT_LT((map_.keyframe(kf).Center() - truth.Inverse().translation).norm(), 0.02) << kf;
    EXPECT_LT(RotationAngleDeg(map_.keyframe(kf).cam_from_world.rotation, truth.rotation), 0.3)
        << kf;
  }
  // Moved points are where they are in the world; merged ones are gone.
  int moved = 0;
  for (const auto& [pid, point] : map_.points()) {
    if (pid < 100000) continue;
    EXPECT_LT((point.position - points_[pid - 100000]).norm(), 0.05) << pid;
    EXPECT_FALSE(point.observations.empty());
    ++moved;
  }
  EXPECT_EQ(moved + report.merged_points, static_cast<int>(second.NumPoints()));
  // The old keyframes now share points with the moved ones.
  EXPECT_FALSE(map_.Covisible(merge->match.keyframe_id).empty());
  bool sees_old = false;
  for (const auto& [other, shared] : map_.Covisible(merge->match.keyframe_id)) {
    sees_old |= other < 5;
  }
  EXPECT_TRUE(sees_old);
  const MapDelta delta = editor.Finish();
  // The moved rows exist (the database moves them): the delta has their new
  // poses and positions, the points made one as culled and their moved
  // observations, no new keyframe.
  EXPECT_TRUE(delta.new_keyframes.empty());
  EXPECT_EQ(delta.keyframe_poses.size(), truths.size());
  EXPECT_EQ(delta.culled_points.size(), static_cast<size_t>(report.merged_points));
  for (point3d_t pid : delta.culled_points) EXPECT_FALSE(map_.HasPoint(pid));
  for (const MapPointRecord& p : delta.upserted_points) EXPECT_EQ(p.map_id, 0);
  for (const auto& [pid, kf] : delta.erased_observations) {
    EXPECT_FALSE(map_.HasPoint(pid) && map_.point(pid).observations.count(kf)) << pid;
  }
  // Every live observation of a moved keyframe is in the database after the
  // move plus the delta: unchanged (the moved row) or added.
  std::set<std::pair<point3d_t, frame_t>> added;
  for (const Observation& o : delta.added_observations) added.insert({o.point_id, o.frame_id});
  for (const auto& [kf, truth] : truths) {
    const Keyframe& k = map_.keyframe(kf);
    for (size_t i = 0; i < k.point_ids.size(); ++i) {
      const point3d_t pid = k.point_ids[i];
      if (pid == kInvalidPoint3dId) continue;
      const bool unchanged = second.HasKeyframe(kf) && second.keyframe(kf).point_ids.size() > i &&
                             second.keyframe(kf).point_ids[i] == pid;
      EXPECT_TRUE(unchanged || added.count({pid, kf})) << pid << " " << kf;
    }
  }
}

TEST_F(LoopDetectionTest, NoMergeWhenTheOtherMapNeverSawThePlace) {
  LoopDetector detector(LoopDetectionOptions(), Shipped(), context_);
  frame_t id = 0;
  for (int k = 0; k < 8; ++k) {
    AddKeyframe(id, 1, PoseAt(50 + 0.2 * k, -2.0 * k), 0);
    detector.Process(map_, id++);
  }
  Map second(1);
  for (int k = 0; k < 10; ++k) {
    AddKeyframe(id, 0, PoseAt(0.1 + 0.2 * k, 1.0 + 2.0 * k), 100000, Sim3d(), &second);
    const PlaceRecognitionResult found = detector.Recognize(second, id++, {&map_});
    EXPECT_FALSE(found.merge.has_value()) << id - 1;
    EXPECT_FALSE(found.loop.has_value()) << id - 1;
  }
}

// The check by projection of a merge's Sim(3) (sim3_check.h): map_ sees
// place 0 in the true world, `second` sees it in frame_of_second.
class Sim3CheckTest : public LoopDetectionTest {
 protected:
  Sim3CheckTest() : second_(1) {
    frame_of_second_.scale = 0.4;
    frame_of_second_.rotation =
        Eigen::Quaterniond(Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitY()));
    frame_of_second_.translation = Eigen::Vector3d(2.0, 0.5, -1.0);
    for (int k = 0; k < 5; ++k) AddKeyframe(k, 0, PoseAt(0.2 * k, 2.0 * k), 0);
    for (int k = 0; k < 6; ++k) {
      AddKeyframe(10 + k, 0, PoseAt(0.1 + 0.25 * k, 1.0 + 2.0 * k), 100000, frame_of_second_,
                  &second_);
    }
  }

  // x_camera of the second map's keyframe `id` = S * x_true_world.
  Sim3d TrueCamFromWorld(frame_t id) const {
    return Sim3d::FromRigid(second_.keyframe(id).cam_from_world) * frame_of_second_;
  }

  Sim3CheckResult Check(frame_t id, const Sim3d& cam_from_world,
                        const Sim3CheckOptions& options = Sim3CheckOptions()) const {
    return CheckSim3ByProjection(second_, id, map_, 2, cam_from_world, context_, options);
  }

  Sim3d frame_of_second_;
  Map second_;
};

TEST_F(Sim3CheckTest, TheTrueSim3PassesInTheKeyframeAndItsNeighbours) {
  const Sim3CheckResult r = Check(13, TrueCamFromWorld(13));
  EXPECT_TRUE(r.passed);
  EXPECT_GE(r.window_points, 1000);
  EXPECT_GE(r.matches, 300);
  EXPECT_EQ(r.confirming_neighbors, 3);
  EXPECT_EQ(r.neighbors_tried, 3);
  EXPECT_NEAR(r.cam_from_candidate_world.scale, TrueCamFromWorld(13).scale, 1e-3);
}

TEST_F(Sim3CheckTest, AWrongScaleThatProjectsRightInTheKeyframeFailsInItsNeighbours) {
  // Scaling the camera's coordinates moves no projection in the keyframe,
  // only in the others, by the baseline between them.
  Sim3d about_camera;
  about_camera.scale = 1.6;
  const Sim3d wrong = about_camera * TrueCamFromWorld(13);
  Sim3CheckOptions unrefined;
  unrefined.refine_iterations = 0;
  const Sim3CheckResult r = Check(13, wrong, unrefined);
  EXPECT_GE(r.coarse_matches, 300);
  EXPECT_GE(r.matches, 300);
  EXPECT_FALSE(r.passed);
  EXPECT_EQ(r.confirming_neighbors, 0);
  // Without the neighbours' check the same Sim(3) would pass.
  unrefined.confirming_neighbors = 0;
  EXPECT_TRUE(Check(13, wrong, unrefined).passed);
  // The refinement on the coarse matches in the neighbours finds the scale.
  const Sim3CheckResult refined = Check(13, wrong);
  EXPECT_TRUE(refined.passed);
  EXPECT_NEAR(refined.cam_from_candidate_world.scale / TrueCamFromWorld(13).scale, 1.0, 0.005);
}

TEST_F(Sim3CheckTest, TheRefinementTakesASlightlyWrongSim3ToTheTrueOne) {
  Sim3d off;
  off.scale = 1.04;
  off.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.004, Eigen::Vector3d::UnitX()));
  off.translation = Eigen::Vector3d(0.01, -0.01, 0.02);
  const Sim3d truth = TrueCamFromWorld(13);
  const Sim3d initial = off * truth;
  const Sim3CheckResult r = Check(13, initial);
  ASSERT_TRUE(r.passed);
  const Sim3d& refined = r.cam_from_candidate_world;
  EXPECT_NEAR(refined.scale / truth.scale, 1.0, 0.005);
  EXPECT_LT(RotationAngleDeg(refined.rotation, truth.rotation), 0.05);
  // The keyframe's centre in the true world.
  const Eigen::Vector3d true_center = truth.Inverse() * Eigen::Vector3d::Zero();
  EXPECT_LT((refined.Inverse() * Eigen::Vector3d::Zero() - true_center).norm(),
            0.2 * (initial.Inverse() * Eigen::Vector3d::Zero() - true_center).norm());
}

TEST_F(Sim3CheckTest, ASim3ThatPutsTheWindowElsewhereFindsNoMatches) {
  // Turned by 10 degrees about the camera: the window's points land in the
  // image, away from their keypoints.
  Sim3d turn;
  turn.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(10 * M_PI / 180, Eigen::Vector3d::UnitY()));
  const Sim3CheckResult r = Check(13, turn * TrueCamFromWorld(13));
  EXPECT_LT(r.coarse_matches, 20);
  EXPECT_FALSE(r.passed);
}

// After a merge's welding BA moved the keyframes it adjusted, the merged
// map's other keyframes follow them (and no fixed keyframe moves).
TEST_F(LoopDetectionTest, TheKeyframesOutsideTheWeldingWindowFollowIt) {
  for (int k = 0; k < 6; ++k) AddKeyframe(k, 0, PoseAt(0.2 * k, 2.0 * k), 0);
  std::unordered_map<frame_t, Rigid3d> before;
  for (frame_t id : map_.KeyframeIds()) before[id] = map_.keyframe(id).cam_from_world;
  const std::unordered_map<point3d_t, MapPoint> points_before = map_.points();
  // The "welding BA" moved keyframes 0 and 1: the world shifted by 5 cm in x
  // under them.
  const Rigid3d shift(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.05, 0, 0));
  for (frame_t id : {0, 1}) {
    map_.keyframe(id).cam_from_world = map_.keyframe(id).cam_from_world * shift.Inverse();
  }
  MapEditor editor(&map_, context_.scale_factors);
  const LoopCorrectionReport report =
      FollowWeldingWindow(before, {2, 3, 4, 5}, LoopCorrectionOptions(), &editor);
  ASSERT_TRUE(report.corrected);
  EXPECT_EQ(report.moved_keyframes, 4);
  EXPECT_EQ(report.keyframes, 6);
  for (frame_t id : {2, 3, 4, 5}) {
    const Eigen::Vector3d expected = before.at(id).Inverse().translation + shift.translation;
    EXPECT_LT((map_.keyframe(id).Center() - expected).norm(), 1e-3) << id;
  }
  for (frame_t id : {0, 1}) {
    EXPECT_LT((map_.keyframe(id).Center() - (before.at(id).Inverse().translation +
                                               shift.translation)).norm(), 1e-12);
  }
  // Points first seen by a keyframe that followed moved with it; the others
  // stay.
  int followed = 0;
  for (const auto& [pid, point] : map_.points()) {
    const MapPoint& old = points_before.at(pid);
    if (old.observations.begin()->first >= 2) {
      EXPECT_LT((point.position - (old.position + shift.translation)).norm(), 1e-3) << pid;
      ++followed;
    } else {
      EXPECT_EQ(point.position, old.position) << pid;
    }
  }
  EXPECT_GT(followed, 0);
  const MapDelta delta = editor.Finish();
  EXPECT_EQ(delta.keyframe_poses.size(), 4u);
}

// The worker in its own thread finds what it finds inline, on snapshots
// taken while the test goes on changing the map, in keyframe order.
TEST_F(LoopDetectionTest, TheWorkerThreadRecognizesAsInline) {
  auto detector = [&] { return std::make_unique<LoopDetector>(LoopDetectionOptions(), Shipped(), context_); };
  PlaceRecognitionWorker inline_worker(detector(), /*in_thread=*/false);
  PlaceRecognitionWorker thread_worker(detector(), /*in_thread=*/true);
  std::vector<Recognition> inline_results;
  frame_t id = 0;
  auto recognize = [&] {
    const MapSnapshot snapshot = std::make_shared<const Map>(map_);
    std::optional<Recognition> r = inline_worker.Recognize(snapshot, id, {});
    ASSERT_TRUE(r.has_value());
    inline_results.push_back(std::move(*r));
    EXPECT_FALSE(thread_worker.Recognize(snapshot, id, {}).has_value());
    ++id;
  };
  for (int k = 0; k < 5; ++k) {
    AddKeyframe(id, 0, PoseAt(0.2 * k, 2.0 * k), 0);
    recognize();
  }
  for (int k = 0; k < 12; ++k) {
    AddKeyframe(id, 1, PoseAt(50 + 0.2 * k, -2.0 * k), 0);
    recognize();
  }
  Sim3d drift;
  drift.scale = 1.1;
  drift.translation = Eigen::Vector3d(0.3, 0.0, -0.2);
  for (int k = 0; k < 6; ++k) {
    AddKeyframe(id, 0, PoseAt(0.1 + 0.2 * k, 1.0 + 2.0 * k), 100000, drift);
    recognize();
  }
  const std::vector<Recognition> thread_results = thread_worker.Take(/*wait=*/true);
  EXPECT_FALSE(thread_worker.Pending());
  ASSERT_EQ(thread_results.size(), inline_results.size());
  int loops = 0;
  for (size_t k = 0; k < thread_results.size(); ++k) {
    const Recognition& a = inline_results[k];
    const Recognition& b = thread_results[k];
    EXPECT_EQ(b.keyframe_id, static_cast<frame_t>(k));
    EXPECT_EQ(b.map_id, 0);
    EXPECT_EQ(a.stats.candidates, b.stats.candidates) << k;
    ASSERT_EQ(a.found.loop.has_value(), b.found.loop.has_value()) << k;
    EXPECT_FALSE(b.found.merge.has_value());
    if (!a.found.loop) continue;
    ++loops;
    EXPECT_EQ(a.found.loop->loop_keyframe_id, b.found.loop->loop_keyframe_id);
    EXPECT_EQ(a.found.loop->num_inliers, b.found.loop->num_inliers);
    EXPECT_EQ(a.found.loop->point_matches, b.found.loop->point_matches);
    EXPECT_EQ(a.found.loop->keyframe_from_loop_keyframe.scale,
              b.found.loop->keyframe_from_loop_keyframe.scale);
  }
  EXPECT_GE(loops, 1);  // The premise: the revisit closes a loop.
  EXPECT_TRUE(thread_worker.Take(/*wait=*/true).empty());  // Taken once.
}

// Erased keyframes are no candidates, in the order the commands were sent;
// an error in the thread reaches Take and the next command.
TEST_F(LoopDetectionTest, TheWorkerThreadKeepsTheCommandOrderAndReportsErrors) {
  PlaceRecognitionWorker worker(
      std::make_unique<LoopDetector>(LoopDetectionOptions(), Shipped(), context_),
      /*in_thread=*/true);
  // The premise: without the erasure the revisit is a loop.
  PlaceRecognitionWorker unerased(
      std::make_unique<LoopDetector>(LoopDetectionOptions(), Shipped(), context_),
      /*in_thread=*/true);
  frame_t id = 0;
  std::vector<frame_t> first_place;
  for (int k = 0; k < 5; ++k) {
    AddKeyframe(id, 0, PoseAt(0.2 * k, 2.0 * k), 0);
    first_place.push_back(id++);
  }
  for (int k = 0; k < 12; ++k) AddKeyframe(id++, 1, PoseAt(50 + 0.2 * k, -2.0 * k), 0);
  std::vector<frame_t> all = first_place;
  for (frame_t k = 5; k < id; ++k) all.push_back(k);
  worker.Index(std::make_shared<const Map>(map_), all);
  unerased.Index(std::make_shared<const Map>(map_), all);
  // Every keyframe of place 0 is forgotten before the revisit comes.
  worker.Erase(first_place);
  for (int k = 0; k < 6; ++k) {
    AddKeyframe(id, 0, PoseAt(0.1 + 0.2 * k, 1.0 + 2.0 * k), 100000);
    worker.Recognize(std::make_shared<const Map>(map_), id, {});
    unerased.Recognize(std::make_shared<const Map>(map_), id++, {});
  }
  for (const Recognition& r : worker.Take(/*wait=*/true)) {
    EXPECT_FALSE(r.found.loop.has_value()) << r.keyframe_id;
  }
  int loops = 0;
  for (const Recognition& r : unerased.Take(/*wait=*/true)) loops += r.found.loop.has_value();
  EXPECT_GE(loops, 1);
  // A keyframe the snapshot does not hold.
  worker.Recognize(std::make_shared<const Map>(map_), 999, {});
  EXPECT_THROW(worker.Take(/*wait=*/true), std::exception);
  EXPECT_THROW(worker.Erase({0}), std::exception);
}

}  // namespace
}  // namespace slamdb
