#include "mapping/point_creation.h"

#include <algorithm>
#include <climits>
#include <cstdint>
#include <set>

#include <gtest/gtest.h>

#include "mapping/mapping_test_util.h"

namespace slamdb {
namespace {

class PointCreationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    world_ = test::MakeWorld();
    context_ = MappingContext::Create(world_.camera, world_.scale_factors);
    for (int i = 0; i < 3; ++i) {
      kfs_.push_back(test::MakeKeyframe(world_, 10 + i, test::PathPose(i)));
      truth_.Add(kfs_.back());
    }
  }

  test::SyntheticWorld world_;
  MappingContext context_;
  std::vector<test::SyntheticKeyframe> kfs_;
  test::Truth truth_;
};

TEST_F(PointCreationTest, TriangulatesATruePairNearTheTruth) {
  const Keyframe& a = kfs_[0].keyframe;
  const Keyframe& b = kfs_[2].keyframe;
  int tested = 0;
  for (size_t i = 0; i < kfs_[0].truth.size() && tested < 50; ++i) {
    const int t = kfs_[0].truth[i];
    if (t < 0) continue;
    const auto it = std::find(kfs_[2].truth.begin(), kfs_[2].truth.end(), t);
    if (it == kfs_[2].truth.end()) continue;
    const int j = static_cast<int>(it - kfs_[2].truth.begin());
    const auto x = TriangulateKeypointPair(a, static_cast<int>(i), b, j,
                                           context_, PointCreationOptions());
    ASSERT_TRUE(x.has_value()) << "point " << t;
    const double depth = (a.cam_from_world * world_.points[t]).z();
    EXPECT_LT((*x - world_.points[t]).norm(), 0.1 * depth);
    ++tested;
  }
  EXPECT_EQ(tested, 50);
}

TEST_F(PointCreationTest, RejectsLowParallaxAndInconsistentScale) {
  const Keyframe& a = kfs_[0].keyframe;
  int i = 0;
  while (kfs_[0].truth[i] < 0) ++i;
  const int t = kfs_[0].truth[i];
  const int j = static_cast<int>(
      std::find(kfs_[2].truth.begin(), kfs_[2].truth.end(), t) -
      kfs_[2].truth.begin());
  ASSERT_LT(j, static_cast<int>(kfs_[2].truth.size()));
  // The same keypoint in the same pose: no parallax.
  EXPECT_FALSE(
      TriangulateKeypointPair(a, i, a, i, context_, PointCreationOptions()));
  // The match claims octave 7 in one view and its own octave in the other
  // at about the same distance: scale inconsistent.
  Keyframe b = kfs_[2].keyframe;
  auto features = std::make_shared<FrameFeatures>(*b.features);
  features->keypoints[j].octave = a.keypoints()[i].octave + 5;
  b.features = features;
  PointCreationOptions loose;
  loose.reprojection_chi2 = 1e9;  // Only the scale test can reject.
  EXPECT_TRUE(TriangulateKeypointPair(a, i, kfs_[2].keyframe, j, context_, loose));
  EXPECT_FALSE(TriangulateKeypointPair(a, i, b, j, context_, loose));
}

TEST_F(PointCreationTest, CreatesCorrectPointsFromNeighbours) {
  IdSource ids(1000);
  const std::vector<const test::SyntheticKeyframe*> kfs = {&kfs_[0], &kfs_[1],
                                                           &kfs_[2]};
  // Plant a fifth of the common points so that the keyframes are covisible.
  std::vector<int> planted;
  const std::vector<int> common = test::CommonLabels(kfs);
  for (size_t k = 0; k < common.size(); k += 5) planted.push_back(common[k]);
  Map map = test::MakeMapWithPoints(0, kfs, world_, planted, &ids);
  const size_t num_planted = map.NumPoints();
  MapEditor editor(&map, world_.scale_factors);
  const std::vector<point3d_t> created =
      CreateNewMapPoints(12, context_, PointCreationOptions(), &ids, &editor);

  EXPECT_EQ(map.NumPoints(), num_planted + created.size());
  // Most common points that were not planted come back.
  EXPECT_GT(created.size(), 0.7 * (common.size() - planted.size()));
  std::set<int> labels;
  std::vector<double> rel_errors;
  for (point3d_t pid : created) {
    EXPECT_GE(pid, 1000);
    const MapPoint& p = map.point(pid);
    EXPECT_EQ(p.first_keyframe, 12);
    EXPECT_EQ(p.origin, PointOrigin::kTracking);
    EXPECT_EQ(p.observations.size(), 2u);
    EXPECT_TRUE(p.observations.count(12));
    const int label = truth_.LabelOf(p);
    ASSERT_GE(label, 0) << "point " << pid << " from a wrong match";
    EXPECT_TRUE(labels.insert(label).second) << "label " << label << " twice";
    const double depth = (map.keyframe(12).cam_from_world * p.position).z();
    rel_errors.push_back((p.position - world_.points[label]).norm() / depth);
  }
  std::sort(rel_errors.begin(), rel_errors.end());
  EXPECT_LT(rel_errors[rel_errors.size() / 2], 0.02);
  EXPECT_LT(rel_errors.back(), 0.15);
  // Distractor and decoy keypoints observe nothing.
  for (const auto& [fid, kf] : map.keyframes()) {
    for (size_t i = 0; i < kf.point_ids.size(); ++i) {
      if (truth_.LabelOf(fid, static_cast<int>(i)) < 0) {
        EXPECT_EQ(kf.point_ids[i], kInvalidPoint3dId);
      }
    }
  }
  // The delta reports them.
  const MapDelta delta = editor.Finish();
  EXPECT_EQ(delta.upserted_points.size(), created.size());
  EXPECT_EQ(delta.added_observations.size(), 2 * created.size());
}

TEST_F(PointCreationTest, TemporalNeighboursAreTheNearestInFrameId) {
  // Keyframes without points: nothing is covisible.
  std::vector<test::SyntheticKeyframe> kfs;
  std::vector<const test::SyntheticKeyframe*> ptrs;
  for (frame_t id : {3, 5, 8, 9, 20}) {
    kfs.push_back(test::MakeKeyframe(world_, id, test::PathPose(0)));
  }
  for (const auto& kf : kfs) ptrs.push_back(&kf);
  IdSource ids;
  const Map map = test::MakeMapWithPoints(0, ptrs, world_, {}, &ids);
  PointCreationOptions options;
  options.num_temporal_neighbors = 0;
  EXPECT_TRUE(TriangulationNeighbors(map, 8, context_, options).empty());
  options.num_temporal_neighbors = 3;
  EXPECT_EQ(TriangulationNeighbors(map, 8, context_, options),
            std::vector<frame_t>({9, 5, 3}));
  // Forward tracking: the predecessors, nearest first.
  EXPECT_EQ(TriangulationNeighbors(map, 20, context_, options),
            std::vector<frame_t>({9, 8, 5}));
  // A tie goes to the earlier keyframe; fewer keyframes than asked for.
  options.num_temporal_neighbors = 10;
  EXPECT_EQ(TriangulationNeighbors(map, 5, context_, options),
            std::vector<frame_t>({3, 8, 9, 20}));
  // Degraded keyframes (fewer keypoints than temporal_min_keypoints) get
  // and give none.
  size_t fewest = SIZE_MAX;
  for (const auto& [id, kf] : map.keyframes()) fewest = std::min(fewest, kf.keypoints().size());
  const size_t at_5 = map.keyframe(5).keypoints().size();
  options.temporal_min_keypoints = static_cast<int>(fewest);
  EXPECT_EQ(TriangulationNeighbors(map, 5, context_, options).size(), 4u);
  options.temporal_min_keypoints = static_cast<int>(at_5 + 1);
  EXPECT_TRUE(TriangulationNeighbors(map, 5, context_, options).empty());
}

// Only while the covisible keyframes are fewer than num_neighbors (ORB-SLAM3).
TEST_F(PointCreationTest, TemporalNeighboursOnlyFillUpTheCovisibleOnes) {
  IdSource ids;
  const std::vector<const test::SyntheticKeyframe*> kfs = {&kfs_[0], &kfs_[1], &kfs_[2]};
  std::vector<int> planted = test::CommonLabels(kfs);
  planted.resize(std::min<size_t>(planted.size(), 100));
  Map map = test::MakeMapWithPoints(0, kfs, world_, planted, &ids);
  const test::SyntheticKeyframe far = test::MakeKeyframe(world_, 30, test::PathPose(0));
  map.AddKeyframe(far.keyframe);  // No points: covisible with none.
  PointCreationOptions options;
  options.num_temporal_neighbors = 3;
  options.num_neighbors = 2;  // 12 has two covisible keyframes.
  std::vector<frame_t> two = TriangulationNeighbors(map, 12, context_, options);
  std::sort(two.begin(), two.end());
  EXPECT_EQ(two, std::vector<frame_t>({10, 11}));
  options.num_neighbors = 3;
  const std::vector<frame_t> more = TriangulationNeighbors(map, 12, context_, options);
  ASSERT_EQ(more.size(), 3u);
  EXPECT_EQ(more.back(), 30);
}

TEST_F(PointCreationTest, TemporalNeighboursTriangulateWithoutCovisibility) {
  // Keyframes 10 and 11 share planted points; 12 has none, so it is covisible
  // with nothing and only its temporal neighbours give it new points.
  IdSource ids(1000);
  const std::vector<const test::SyntheticKeyframe*> kfs = {&kfs_[0], &kfs_[1]};
  const std::vector<int> common = test::CommonLabels(kfs);
  std::vector<int> planted;
  for (size_t k = 0; k < common.size(); k += 5) planted.push_back(common[k]);
  Map map = test::MakeMapWithPoints(0, kfs, world_, planted, &ids);
  map.AddKeyframe(kfs_[2].keyframe);
  MapEditor editor(&map, world_.scale_factors);
  PointCreationOptions options;
  options.num_temporal_neighbors = 0;
  EXPECT_TRUE(CreateNewMapPoints(12, context_, options, &ids, &editor).empty());
  options.num_temporal_neighbors = 2;
  const std::vector<point3d_t> created =
      CreateNewMapPoints(12, context_, options, &ids, &editor);
  ASSERT_GT(created.size(), 50u);
  std::set<frame_t> partners;
  for (point3d_t pid : created) {
    const MapPoint& p = map.point(pid);
    ASSERT_GE(truth_.LabelOf(p), 0) << "point " << pid << " from a wrong match";
    for (const auto& [fid, idx] : p.observations) partners.insert(fid);
  }
  EXPECT_EQ(partners, std::set<frame_t>({10, 11, 12}));
}

TEST_F(PointCreationTest, RecoveredKeyframesMakeRecoveryPoints) {
  IdSource ids;
  kfs_[2].keyframe.from_recovery = true;
  const std::vector<const test::SyntheticKeyframe*> kfs = {&kfs_[0], &kfs_[2]};
  const std::vector<int> common = test::CommonLabels(kfs);
  std::vector<int> planted(common.begin(), common.begin() + 40);
  Map map = test::MakeMapWithPoints(0, kfs, world_, planted, &ids);
  MapEditor editor(&map, world_.scale_factors);
  const std::vector<point3d_t> created =
      CreateNewMapPoints(12, context_, PointCreationOptions(), &ids, &editor);
  ASSERT_FALSE(created.empty());
  for (point3d_t pid : created) {
    EXPECT_EQ(map.point(pid).origin, PointOrigin::kRecovery);
  }
}

TEST_F(PointCreationTest, PointsNearerThanAShareOfTheMedianDepthAreDropped) {
  const std::vector<const test::SyntheticKeyframe*> kfs = {&kfs_[0], &kfs_[1],
                                                           &kfs_[2]};
  std::vector<int> planted;
  const std::vector<int> common = test::CommonLabels(kfs);
  for (size_t k = 0; k < common.size(); k += 5) planted.push_back(common[k]);
  // The same map twice: points made without the test and with it.
  const auto create = [&](double share, Map* map) {
    IdSource ids;
    *map = test::MakeMapWithPoints(0, kfs, world_, planted, &ids);
    MapEditor editor(map, world_.scale_factors);
    PointCreationOptions options;
    options.min_depth_share = share;
    return CreateNewMapPoints(12, context_, options, &ids, &editor);
  };
  Map all_map(0), near_dropped_map(0);
  const std::vector<point3d_t> all = create(0.0, &all_map);
  const double share = 0.9;
  const std::vector<point3d_t> kept = create(share, &near_dropped_map);
  // Depth share of a point in the keyframes that observe it, against each
  // one's median depth of the planted points (what the test sees).
  Map planted_map(0);
  {
    IdSource ids;
    planted_map = test::MakeMapWithPoints(0, kfs, world_, planted, &ids);
  }
  const auto min_share = [&](const Map& map, point3d_t pid) {
    double lowest = 1e9;
    for (const auto& [fid, idx] : map.point(pid).observations) {
      const double depth = (map.keyframe(fid).cam_from_world * map.point(pid).position).z();
      lowest = std::min(lowest, depth / *SceneMedianDepth(planted_map, fid));
    }
    return lowest;
  };
  size_t near = 0;
  for (point3d_t pid : all) near += min_share(all_map, pid) < share;
  ASSERT_GT(near, 0u) << "the scene has no point the test would drop";
  EXPECT_LT(kept.size(), all.size());
  for (point3d_t pid : kept) {
    EXPECT_GE(min_share(near_dropped_map, pid), share * (1 - 1e-9)) << pid;
  }
}

TEST_F(PointCreationTest, ShortBaselineIsSkipped) {
  IdSource ids;
  // A keyframe 1 mm from another: baseline / depth far below 0.01.
  test::SyntheticKeyframe near =
      test::MakeKeyframe(world_, 20, test::PathPose(0, 0.0));
  near.keyframe.cam_from_world.translation += Eigen::Vector3d(0.001, 0, 0);
  truth_.Add(near);
  const std::vector<const test::SyntheticKeyframe*> kfs = {&kfs_[0], &near};
  const std::vector<int> common = test::CommonLabels(kfs);
  std::vector<int> planted(common.begin(), common.begin() + 40);
  Map map = test::MakeMapWithPoints(0, kfs, world_, planted, &ids);
  MapEditor editor(&map, world_.scale_factors);
  EXPECT_TRUE(
      CreateNewMapPoints(20, context_, PointCreationOptions(), &ids, &editor)
          .empty());
}

}  // namespace
}  // namespace slamdb
