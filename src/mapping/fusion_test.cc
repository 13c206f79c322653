#include "mapping/fusion.h"

#include <gtest/gtest.h>

#include "mapping/mapping_test_util.h"

namespace slamdb {
namespace {

class FusionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    world_ = test::MakeWorld();
    context_ = MappingContext::Create(world_.camera, world_.scale_factors);
    for (int i = 0; i < 4; ++i) {
      kfs_.push_back(test::MakeKeyframe(world_, i, test::PathPose(i)));
      truth_.Add(kfs_.back());
    }
    for (const auto& kf : kfs_) ptrs_.push_back(&kf);
  }

  // Adds a point at the true position of `label` observed by the given
  // keyframes only.
  point3d_t AddPoint(Map* map, int label, const std::vector<int>& kf_indices,
                     IdSource* ids) {
    MapPoint p;
    p.id = ids->NewPointId();
    p.position = world_.points[label];
    map->AddPoint(p);
    for (int k : kf_indices) {
      const auto& truth = kfs_[k].truth;
      const int idx = static_cast<int>(
          std::find(truth.begin(), truth.end(), label) - truth.begin());
      map->AddObservation(p.id, kfs_[k].keyframe.frame_id, idx);
    }
    map->UpdateDescriptor(p.id);
    map->UpdateNormalAndDepth(p.id, world_.scale_factors);
    return p.id;
  }

  test::SyntheticWorld world_;
  MappingContext context_;
  std::vector<test::SyntheticKeyframe> kfs_;
  std::vector<const test::SyntheticKeyframe*> ptrs_;
  test::Truth truth_;
};

TEST_F(FusionTest, MergesPlantedDuplicates) {
  IdSource ids;
  const std::vector<int> common = test::CommonLabels(ptrs_);
  ASSERT_GT(common.size(), 200u);
  // Points 0, 2, 4, ... of the common ones are single points seen by all
  // four keyframes (they make the keyframes covisible); points 1, 3, 5, ...
  // are split into a duplicate pair: one seen by keyframes 0 and 1, the
  // other by 2 and 3.
  Map map(0);
  for (const auto& kf : kfs_) map.AddKeyframe(kf.keyframe);
  std::vector<std::pair<point3d_t, point3d_t>> duplicates;
  for (size_t k = 0; k < 200; ++k) {
    if (k % 2 == 0) {
      AddPoint(&map, common[k], {0, 1, 2, 3}, &ids);
    } else {
      const point3d_t a = AddPoint(&map, common[k], {0, 1}, &ids);
      const point3d_t b = AddPoint(&map, common[k], {2, 3}, &ids);
      duplicates.emplace_back(a, b);
    }
  }
  KeypointGridCache grids;
  MapEditor editor(&map, world_.scale_factors);
  const int fused =
      SearchInNeighbors(3, context_, FusionOptions(), &grids, &editor);
  EXPECT_GE(fused, 90);

  int merged = 0;
  for (const auto& [a, b] : duplicates) {
    const bool has_a = map.HasPoint(a), has_b = map.HasPoint(b);
    EXPECT_NE(has_a, has_b) << "exactly one of " << a << ", " << b;
    const point3d_t survivor = has_a ? a : b;
    if (map.HasPoint(survivor) &&
        map.point(survivor).observations.size() == 4) {
      ++merged;
    }
  }
  EXPECT_GE(merged, 90);  // Of 100 planted duplicates.
  // No point mixes world points.
  for (const auto& [pid, p] : map.points()) {
    EXPECT_GE(truth_.LabelOf(p), 0) << "point " << pid;
  }
  EXPECT_EQ(editor.merges().size(),
            static_cast<size_t>(100 - std::count_if(
                                          duplicates.begin(), duplicates.end(),
                                          [&](const auto& d) {
                                            return map.HasPoint(d.first) &&
                                                   map.HasPoint(d.second);
                                          })));
  const MapDelta delta = editor.Finish();
  EXPECT_EQ(delta.culled_points.size(), editor.merges().size());
}

TEST_F(FusionTest, AddsMissingObservations) {
  IdSource ids;
  const std::vector<int> common = test::CommonLabels(ptrs_);
  Map map(0);
  for (const auto& kf : kfs_) map.AddKeyframe(kf.keyframe);
  // Seen by keyframes 0-2 only; keyframe 3 has a free keypoint for each.
  std::vector<point3d_t> pids;
  for (size_t k = 0; k < 100; ++k) {
    pids.push_back(AddPoint(&map, common[k], {0, 1, 2}, &ids));
  }
  KeypointGridCache grids;
  MapEditor editor(&map, world_.scale_factors);
  const int fused =
      FuseIntoKeyframe(3, pids, context_, FusionOptions(), &grids, &editor);
  EXPECT_GE(fused, 90);
  int correct = 0;
  for (point3d_t pid : pids) {
    const MapPoint& p = map.point(pid);
    if (!p.observations.count(3)) continue;
    EXPECT_EQ(truth_.LabelOf(3, p.observations.at(3)), truth_.LabelOf(p));
    correct += truth_.LabelOf(p) >= 0;
  }
  EXPECT_EQ(correct, fused);
  EXPECT_EQ(editor.Finish().added_observations.size(),
            static_cast<size_t>(fused));
}

TEST_F(FusionTest, PointsBehindOrFarAreNotFused) {
  IdSource ids;
  Map map(0);
  for (const auto& kf : kfs_) map.AddKeyframe(kf.keyframe);
  const std::vector<int> common = test::CommonLabels(ptrs_);
  const point3d_t pid = AddPoint(&map, common[0], {0, 1, 2}, &ids);
  // Its depth range says it can only be matched much closer than it is.
  map.point(pid).max_distance = 1.0;
  map.point(pid).min_distance = 0.5;
  KeypointGridCache grids;
  MapEditor editor(&map, world_.scale_factors);
  EXPECT_EQ(FuseIntoKeyframe(3, {pid}, context_, FusionOptions(), &grids,
                             &editor),
            0);
}

}  // namespace
}  // namespace slamdb
