// Tests of the atlas, the map editor's journal and the mapping context.
#include "mapping/atlas.h"

#include <gtest/gtest.h>

#include "mapping/map_editor.h"
#include "mapping/mapping_context.h"
#include "mapping/mapping_test_util.h"
#include "util/check.h"

namespace slamdb {
namespace {

Keyframe MakeKeyframe(frame_t id, int num_keypoints, double x = 0) {
  auto features = std::make_shared<FrameFeatures>();
  features->keypoints.resize(num_keypoints);
  features->descriptors.assign(num_keypoints * kDescriptorBytes, 0);
  for (int i = 0; i < num_keypoints; ++i) {
    features->descriptors[i * kDescriptorBytes] = static_cast<uint8_t>(i);
  }
  Keyframe kf;
  kf.frame_id = id;
  kf.cam_from_world.translation = Eigen::Vector3d(-x, 0, 0);
  kf.features = features;
  return kf;
}

MapPoint MakePoint(point3d_t id, double z = 5) {
  MapPoint p;
  p.id = id;
  p.position = Eigen::Vector3d(0, 0, z);
  return p;
}

Map TwoKeyframeMap(map_t id) {
  Map map(id);
  map.AddKeyframe(MakeKeyframe(3, 5));
  map.AddKeyframe(MakeKeyframe(1, 5, 0.1));
  map.AddPoint(MakePoint(10));
  map.AddObservation(10, 1, 0);
  map.AddObservation(10, 3, 0);
  return map;
}

TEST(Atlas, NewMapsBecomeActiveAndOldOnesStay) {
  Atlas atlas;
  EXPECT_EQ(atlas.active(), nullptr);
  MapEntry& a = atlas.AddMap(TwoKeyframeMap(4));
  EXPECT_EQ(a.first_keyframe, 1);
  EXPECT_EQ(a.num_keyframes_inserted, 2);
  EXPECT_EQ(atlas.active_map_id(), 4);
  atlas.AddMap(TwoKeyframeMap(2));
  EXPECT_EQ(atlas.active_map_id(), 2);
  EXPECT_EQ(atlas.MapIds(), std::vector<map_t>({2, 4}));
  EXPECT_TRUE(atlas.entry(4).map.HasPoint(10));
  EXPECT_THROW(atlas.AddMap(TwoKeyframeMap(4)), CheckError);
  EXPECT_THROW(atlas.entry(7), CheckError);
  EXPECT_THROW(atlas.AddMap(Map(9)), CheckError);  // No keyframe.
}

TEST(Atlas, MergedMapsLiveOnInTheirSurvivor) {
  Atlas atlas;
  atlas.AddMap(TwoKeyframeMap(1));
  atlas.AddMap(TwoKeyframeMap(2));
  atlas.AddMap(TwoKeyframeMap(3));
  atlas.RetireMerged(3, 2);  // The newest into an older one...
  EXPECT_EQ(atlas.active_map_id(), 2);
  EXPECT_FALSE(atlas.HasMap(3));
  EXPECT_EQ(atlas.Survivor(3), 2);
  atlas.RetireMerged(2, 1);  // ...and that one into the first.
  EXPECT_EQ(atlas.Survivor(3), 1);
  EXPECT_EQ(atlas.Survivor(2), 1);
  EXPECT_EQ(atlas.Survivor(1), 1);
  EXPECT_EQ(atlas.Survivor(7), kInvalidMapId);
  EXPECT_EQ(atlas.MapIds(), std::vector<map_t>({1}));
  EXPECT_THROW(atlas.RetireMerged(1, 1), CheckError);
  atlas.AddMap(TwoKeyframeMap(4));
  atlas.Activate(1);
  EXPECT_EQ(atlas.active_map_id(), 1);
  EXPECT_THROW(atlas.Activate(3), CheckError);
  EXPECT_THROW(atlas.RetireMerged(2, 1), CheckError);  // Gone already.
}

TEST(MapEntry, ResolveFollowsMerges) {
  MapEntry e(TwoKeyframeMap(0));
  e.map.AddPoint(MakePoint(11));
  e.replaced_by[5] = 7;
  e.replaced_by[7] = 10;
  e.replaced_by[8] = 9;  // 9 was culled.
  EXPECT_EQ(e.Resolve(10), 10);
  EXPECT_EQ(e.Resolve(5), 10);
  EXPECT_EQ(e.Resolve(8), kInvalidPoint3dId);
  EXPECT_EQ(e.Resolve(12), kInvalidPoint3dId);
  e.replaced_by[20] = 21;
  e.replaced_by[21] = 20;  // A cycle must not hang.
  EXPECT_EQ(e.Resolve(20), kInvalidPoint3dId);
}

TEST(MapEditor, NothingDoneIsEmpty) {
  Map map = TwoKeyframeMap(0);
  MapEditor editor(&map, {1.0});
  EXPECT_TRUE(editor.Finish().empty());
  EXPECT_EQ(editor.Finish().map_id, 0);
}

TEST(MapEditor, ReportsNetChanges) {
  Map map = TwoKeyframeMap(0);
  MapEditor editor(&map, {1.0, 1.2});
  // A point created and culled in the same edit leaves no trace.
  editor.AddPoint(MakePoint(20));
  editor.AddObservation(20, 1, 1);
  editor.ErasePoint(20);
  // Moving an observation to another keypoint: added (an upsert).
  editor.AddObservation(10, 3, 2);
  // A new point taking keypoint 0 of keyframe 1 from point 10.
  editor.AddPoint(MakePoint(21));
  editor.AddObservation(21, 1, 0);
  const MapDelta d = editor.Finish();
  ASSERT_EQ(d.upserted_points.size(), 2u);
  EXPECT_EQ(d.upserted_points[0].point_id, 10);
  EXPECT_EQ(d.upserted_points[1].point_id, 21);
  EXPECT_TRUE(d.culled_points.empty());
  EXPECT_EQ(d.erased_observations,
            (std::vector<std::pair<point3d_t, frame_t>>{{10, 1}}));
  ASSERT_EQ(d.added_observations.size(), 2u);
  EXPECT_EQ(d.added_observations[0].point_id, 10);
  EXPECT_EQ(d.added_observations[0].frame_id, 3);
  EXPECT_EQ(d.added_observations[0].keypoint_idx, 2);
  EXPECT_EQ(d.added_observations[1].point_id, 21);
  EXPECT_TRUE(d.new_keyframes.empty());
  EXPECT_TRUE(d.keyframe_poses.empty());
}

TEST(MapEditor, ObservationDroppedAndRestoredIsNoChange) {
  Map map = TwoKeyframeMap(0);
  map.AddKeyframe(MakeKeyframe(5, 3));
  map.AddObservation(10, 5, 1);
  MapEditor editor(&map, {1.0});
  editor.EraseObservation(10, 5);
  editor.AddObservation(10, 5, 1);
  EXPECT_TRUE(editor.Finish().erased_observations.empty());
  EXPECT_TRUE(editor.Finish().added_observations.empty());
}

TEST(MapEditor, ErasingTooManyObservationsCullsThePoint) {
  Map map = TwoKeyframeMap(0);
  MapEditor editor(&map, {1.0});
  EXPECT_TRUE(editor.EraseObservation(10, 1, /*min_remaining=*/2));
  EXPECT_FALSE(map.HasPoint(10));
  EXPECT_FALSE(editor.EraseObservation(10, 1, 2) && map.HasPoint(10));
  const MapDelta d = editor.Finish();
  EXPECT_EQ(d.culled_points, std::vector<point3d_t>({10}));
  EXPECT_EQ(d.erased_observations.size(), 2u);
}

TEST(MapEditor, NamesTheKeyframesACorrectionMovedWithTheirPosesBefore) {
  Map map = TwoKeyframeMap(0);
  const Rigid3d pose3 = map.keyframe(3).cam_from_world;
  MapEditor editor(&map, {1.0});
  Rigid3d local;
  local.translation = Eigen::Vector3d(1, 0, 0);
  editor.SetKeyframePose(1, local);  // Local BA, before the correction.
  EXPECT_TRUE(editor.Finish().corrected_keyframes.empty());
  editor.BeginCorrection();
  Rigid3d corrected;
  corrected.translation = Eigen::Vector3d(0, 0, 2);
  editor.SetKeyframePose(3, corrected);
  editor.BeginCorrection();  // A second call does not move the start.
  editor.SetKeyframePose(3, corrected);
  const MapDelta d = editor.Finish();
  ASSERT_EQ(d.keyframe_poses.size(), 2u);
  ASSERT_EQ(d.corrected_keyframes.size(), 1u);
  EXPECT_EQ(d.corrected_keyframes[0].first, 3);
  EXPECT_EQ(d.corrected_keyframes[0].second.translation, pose3.translation);
}

TEST(MapEditor, KeyframesNewErasedAndMoved) {
  Map map = TwoKeyframeMap(0);
  MapEditor editor(&map, {1.0});
  Keyframe kf = MakeKeyframe(8, 5);
  kf.point_ids.assign(5, kInvalidPoint3dId);
  kf.point_ids[4] = 10;
  editor.AddKeyframe(kf);
  Rigid3d moved;
  moved.translation = Eigen::Vector3d(1, 2, 3);
  editor.SetKeyframePose(1, moved);
  editor.EraseKeyframe(3, /*min_remaining=*/1);
  const MapDelta d = editor.Finish();
  EXPECT_EQ(d.new_keyframes, std::vector<frame_t>({8}));
  EXPECT_EQ(d.erased_keyframes, std::vector<frame_t>({3}));
  ASSERT_EQ(d.keyframe_poses.size(), 2u);
  EXPECT_EQ(d.keyframe_poses[0].first, 1);
  EXPECT_EQ(d.keyframe_poses[0].second.translation, moved.translation);
  EXPECT_EQ(d.keyframe_poses[1].first, 8);
  ASSERT_EQ(d.added_observations.size(), 1u);
  EXPECT_EQ(d.added_observations[0].frame_id, 8);
  EXPECT_EQ(d.erased_observations,
            (std::vector<std::pair<point3d_t, frame_t>>{{10, 3}}));
}

TEST(MapEditor, MarkAllAsNewListsEverything) {
  Map map = TwoKeyframeMap(6);
  MapEditor editor(&map, {1.0});
  editor.MarkAllAsNew();
  const MapDelta d = editor.Finish();
  EXPECT_EQ(d.map_id, 6);
  EXPECT_EQ(d.new_keyframes, std::vector<frame_t>({1, 3}));
  EXPECT_EQ(d.keyframe_poses.size(), 2u);
  ASSERT_EQ(d.upserted_points.size(), 1u);
  EXPECT_EQ(d.upserted_points[0].map_id, 6);
  EXPECT_EQ(d.added_observations.size(), 2u);
}

TEST(MapEditor, RecordConversion) {
  MapPoint p = MakePoint(4, 2.5);
  p.origin = PointOrigin::kRecovery;
  p.first_keyframe = 17;
  p.descriptor[3] = 0xAB;
  const MapPointRecord r = ToMapPointRecord(p, 9);
  EXPECT_EQ(r.point_id, 4);
  EXPECT_EQ(r.map_id, 9);
  EXPECT_EQ(r.position, p.position);
  EXPECT_EQ(r.origin, PointOrigin::kRecovery);
  EXPECT_EQ(r.created_frame_id, 17);
  EXPECT_EQ(r.descriptor, p.descriptor);
  EXPECT_FALSE(r.culled);
}

TEST(MappingContext, PredictOctaveAndBounds) {
  Camera camera = test::MakeWorld().camera;
  const MappingContext c =
      MappingContext::Create(camera, PyramidScaleFactors(8, 1.2));
  MapPoint p;
  p.max_distance = 10.0;
  EXPECT_EQ(c.PredictOctave(p, 10.0), 0);
  EXPECT_EQ(c.PredictOctave(p, 10.0 / 1.2 + 1e-9), 1);
  EXPECT_EQ(c.PredictOctave(p, 10.0 / 1.4), 2);
  EXPECT_EQ(c.PredictOctave(p, 0.1), 7);
  EXPECT_EQ(c.PredictOctave(p, 50.0), 0);
  EXPECT_TRUE(c.InImage(0, 0));
  EXPECT_FALSE(c.InImage(640, 10));
  camera.k1 = -0.1;
  const MappingContext d =
      MappingContext::Create(camera, PyramidScaleFactors(8, 1.2));
  // Barrel distortion: the undistorted image is larger than the sensor.
  EXPECT_LT(d.min_u, 0);
  EXPECT_GT(d.max_u, 640);
  EXPECT_THROW(MappingContext::Create(camera, {2.0}), CheckError);
}

TEST(MappingContext, CovisibleKeyframesAndMedianDepth) {
  const MappingContext c = MappingContext::Create(test::MakeWorld().camera,
                                                  {1.0, 1.2}, /*weight=*/2);
  Map map(0);
  for (frame_t f : {0, 1, 2}) map.AddKeyframe(MakeKeyframe(f, 4));
  for (point3d_t p = 0; p < 3; ++p) map.AddPoint(MakePoint(p, 2.0 + p));
  for (point3d_t p = 0; p < 3; ++p) map.AddObservation(p, 0, p);
  map.AddObservation(0, 1, 0);
  map.AddObservation(1, 1, 1);
  map.AddObservation(2, 2, 2);
  // Keyframe 1 shares 2 points with 0 (an edge), keyframe 2 shares 1.
  EXPECT_EQ(CovisibleKeyframes(map, 0, 0, c), std::vector<frame_t>({1}));
  // Keyframe 2 has no edge: its best neighbour is kept.
  EXPECT_EQ(CovisibleKeyframes(map, 2, 0, c), std::vector<frame_t>({0}));
  EXPECT_DOUBLE_EQ(*SceneMedianDepth(map, 0), 3.0);
  map.AddKeyframe(MakeKeyframe(7, 2));
  EXPECT_FALSE(SceneMedianDepth(map, 7).has_value());
}

}  // namespace
}  // namespace slamdb
