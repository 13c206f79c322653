#include "mapping/culling.h"

#include <gtest/gtest.h>

#include "mapping/mapping_test_util.h"

namespace slamdb {
namespace {

// Keyframes 0..n-1 with `num_keypoints` keypoints each, all at `octave`.
Map MakeMap(int num_keyframes, int num_keypoints, int octave = 0) {
  Map map(0);
  for (int k = 0; k < num_keyframes; ++k) {
    auto features = std::make_shared<FrameFeatures>();
    features->keypoints.resize(num_keypoints);
    for (auto& kp : features->keypoints) kp.octave = octave;
    features->descriptors.assign(num_keypoints * kDescriptorBytes, 0);
    Keyframe kf;
    kf.frame_id = k;
    kf.cam_from_world.translation = Eigen::Vector3d(-0.1 * k, 0, 0);
    kf.features = features;
    map.AddKeyframe(kf);
  }
  return map;
}

// Point `id` at keypoint `idx` of each keyframe in `kfs`.
void AddPoint(Map* map, point3d_t id, int idx, const std::vector<frame_t>& kfs) {
  MapPoint p;
  p.id = id;
  p.position = Eigen::Vector3d(0, 0, 5);
  map->AddPoint(p);
  for (frame_t f : kfs) map->AddObservation(id, f, idx);
}

TEST(CullRecentPoints, FoundRatioAndObservationCount) {
  Map map = MakeMap(4, 10);
  AddPoint(&map, 1, 0, {0, 1});        // Two observations.
  AddPoint(&map, 2, 1, {0, 1, 2});     // Three.
  AddPoint(&map, 3, 2, {0, 1, 2});     // Three, but rarely found.
  map.point(3).visible = 10;
  map.point(3).found = 2;              // 0.2 < 0.25.
  std::vector<RecentPoint> recent = {{1, 5}, {2, 5}, {3, 5}};
  MapEditor editor(&map, {1.0});
  PointCullingOptions options;

  // One keyframe later: only the found ratio counts.
  EXPECT_EQ(CullRecentPoints(6, options, &recent, &editor),
            std::vector<point3d_t>({3}));
  EXPECT_FALSE(map.HasPoint(3));
  ASSERT_EQ(recent.size(), 2u);
  // Two keyframes later: points with <= 2 observations go.
  EXPECT_EQ(CullRecentPoints(7, options, &recent, &editor),
            std::vector<point3d_t>({1}));
  EXPECT_TRUE(map.HasPoint(2));
  ASSERT_EQ(recent.size(), 1u);
  // Three keyframes later: no longer watched.
  EXPECT_TRUE(CullRecentPoints(8, options, &recent, &editor).empty());
  EXPECT_TRUE(recent.empty());
  const MapDelta delta = editor.Finish();
  EXPECT_EQ(delta.culled_points, std::vector<point3d_t>({1, 3}));
  EXPECT_EQ(delta.erased_observations.size(), 5u);
}

TEST(CullRecentPoints, ForgetsPointsNoLongerInTheMap) {
  Map map = MakeMap(2, 4);
  AddPoint(&map, 1, 0, {0, 1});
  std::vector<RecentPoint> recent = {{1, 0}, {77, 0}};
  MapEditor editor(&map, {1.0});
  CullRecentPoints(1, PointCullingOptions(), &recent, &editor);
  ASSERT_EQ(recent.size(), 1u);
  EXPECT_EQ(recent[0].point_id, 1);
}

TEST(IsRedundantKeyframe, CountsObserversAtSameOrFinerScale) {
  // Keyframe 0 sees 10 points at octave 1; keyframes 1-3 see them too.
  Map map = MakeMap(4, 10, /*octave=*/1);
  for (int i = 0; i < 10; ++i) AddPoint(&map, i, i, {0, 1, 2, 3});
  KeyframeCullingOptions options;
  EXPECT_TRUE(IsRedundantKeyframe(map, 0, options));

  // If the others see them two octaves coarser, they do not count.
  Map coarse = MakeMap(4, 10, /*octave=*/3);
  auto f0 = std::make_shared<FrameFeatures>(*coarse.keyframe(0).features);
  for (auto& kp : f0->keypoints) kp.octave = 1;
  coarse.keyframe(0).features = f0;
  for (int i = 0; i < 10; ++i) AddPoint(&coarse, i, i, {0, 1, 2, 3});
  EXPECT_FALSE(IsRedundantKeyframe(coarse, 0, options));

  // With one point of ten seen by keyframe 0 alone: 9/10 is not > 90%.
  map.ErasePoint(9);
  AddPoint(&map, 9, 9, {0});
  EXPECT_FALSE(IsRedundantKeyframe(map, 0, options));
}

TEST(CullRedundantKeyframes, CullsRedundantButNeverTheFirstOrCurrent) {
  // Six keyframes all seeing the same 30 points.
  Map map = MakeMap(6, 30);
  for (int i = 0; i < 30; ++i) AddPoint(&map, i, i, {0, 1, 2, 3, 4, 5});
  const MappingContext context =
      MappingContext::Create(test::MakeWorld().camera, {1.0, 1.2, 1.44});
  MapEditor editor(&map, context.scale_factors);
  const std::vector<frame_t> culled = CullRedundantKeyframes(
      /*current=*/5, /*protected=*/0, context, KeyframeCullingOptions(),
      /*min_observations_after_erase=*/3, &editor);
  // 1, 2 and 3 are culled in turn; then keyframe 4's points are seen by only
  // two others (0 and 5).
  EXPECT_EQ(culled, std::vector<frame_t>({1, 2, 3}));
  EXPECT_TRUE(map.HasKeyframe(0));
  EXPECT_TRUE(map.HasKeyframe(4));
  EXPECT_TRUE(map.HasKeyframe(5));
  EXPECT_EQ(map.NumPoints(), 30u);
  for (const auto& [pid, p] : map.points()) EXPECT_EQ(p.observations.size(), 3u);
  const MapDelta delta = editor.Finish();
  EXPECT_EQ(delta.erased_keyframes, culled);
  EXPECT_EQ(delta.erased_observations.size(), 90u);
  EXPECT_TRUE(delta.culled_points.empty());
}

TEST(CullRedundantKeyframes, ErasingAKeyframeCullsThinPoints) {
  // Points seen by 5 keyframes are redundant for keyframe 1; a point seen by
  // keyframes 1, 2 and 3 only drops to 2 observations and is culled.
  Map map = MakeMap(5, 40);
  for (int i = 0; i < 39; ++i) AddPoint(&map, i, i, {0, 1, 2, 3, 4});
  AddPoint(&map, 39, 39, {1, 2, 3});
  const MappingContext context =
      MappingContext::Create(test::MakeWorld().camera, {1.0, 1.2});
  MapEditor editor(&map, context.scale_factors);
  const std::vector<frame_t> culled = CullRedundantKeyframes(
      4, 0, context, KeyframeCullingOptions(), 3, &editor);
  ASSERT_FALSE(culled.empty());
  EXPECT_EQ(culled[0], 1);
  EXPECT_FALSE(map.HasPoint(39));
  const MapDelta delta = editor.Finish();
  EXPECT_EQ(delta.culled_points, std::vector<point3d_t>({39}));
}

}  // namespace
}  // namespace slamdb
