#include "scene/map.h"

#include <algorithm>
#include <random>

#include <gtest/gtest.h>

#include "util/check.h"

namespace slamdb {
namespace {

Keyframe MakeKeyframe(frame_t id, int num_keypoints, double x) {
  Keyframe kf;
  kf.frame_id = id;
  kf.cam_from_world.translation = Eigen::Vector3d(-x, 0, 0);
  auto features = std::make_shared<FrameFeatures>();
  features->keypoints.resize(num_keypoints);
  features->descriptors.assign(num_keypoints * kDescriptorBytes, 0);
  for (int i = 0; i < num_keypoints; ++i) {
    features->descriptors[i * kDescriptorBytes] = static_cast<uint8_t>(i);
  }
  kf.features = features;
  return kf;
}

MapPoint MakePoint(point3d_t id) {
  MapPoint p;
  p.id = id;
  p.position = Eigen::Vector3d(0, 0, 5);
  return p;
}

TEST(Map, ObservationsStayConsistentBothWays) {
  Map map(0);
  map.AddKeyframe(MakeKeyframe(0, 10, 0));
  map.AddKeyframe(MakeKeyframe(5, 10, 1));
  map.AddPoint(MakePoint(1));
  map.AddPoint(MakePoint(2));
  map.AddObservation(1, 0, 3);
  map.AddObservation(1, 5, 4);
  map.AddObservation(2, 0, 7);
  EXPECT_EQ(map.keyframe(0).point_ids[3], 1);
  EXPECT_EQ(map.point(1).observations.size(), 2u);
  // Re-pointing keypoint 3 of keyframe 0 to point 2 moves point 2's
  // observation in keyframe 0 and drops point 1's.
  map.AddObservation(2, 0, 3);
  EXPECT_EQ(map.keyframe(0).point_ids[7], kInvalidPoint3dId);
  EXPECT_EQ(map.keyframe(0).point_ids[3], 2);
  EXPECT_EQ(map.point(1).observations.count(0), 0u);
  EXPECT_EQ(map.point(2).observations.at(0), 3);
}

TEST(Map, CovisibilityCountsSharedPoints) {
  Map map(0);
  for (frame_t id : {0, 1, 2}) map.AddKeyframe(MakeKeyframe(id, 20, id));
  for (point3d_t p = 0; p < 10; ++p) {
    map.AddPoint(MakePoint(p));
    map.AddObservation(p, 0, static_cast<int32_t>(p));
    map.AddObservation(p, 1, static_cast<int32_t>(p));
    if (p < 3) map.AddObservation(p, 2, static_cast<int32_t>(p));
  }
  const auto cov = map.Covisible(0);
  ASSERT_EQ(cov.size(), 2u);
  EXPECT_EQ(cov[0], std::make_pair(frame_t{1}, 10));
  EXPECT_EQ(cov[1], std::make_pair(frame_t{2}, 3));
  EXPECT_EQ(map.Covisible(0, 5).size(), 1u);
}

// The cached covisibility graph equals a recount from the observations
// after every kind of edit, in random order.
TEST(Map, CovisibilityGraphFollowsEveryEdit) {
  Map map(0);
  std::mt19937 rng(7);
  constexpr int kKeypoints = 40;
  frame_t next_frame = 0;
  point3d_t next_point = 0;
  std::vector<frame_t> frames;
  std::vector<point3d_t> points;
  const auto pick = [&rng](const auto& v) {
    return v[std::uniform_int_distribution<size_t>(0, v.size() - 1)(rng)];
  };
  const auto check_all = [&map](int step) {
    for (frame_t id : map.KeyframeIds()) {
      ASSERT_EQ(map.Covisible(id), map.CovisibleFromObservations(id))
          << "keyframe " << id << " after step " << step;
      ASSERT_EQ(map.Covisible(id, 3), map.CovisibleFromObservations(id, 3));
    }
  };
  for (int step = 0; step < 3000; ++step) {
    const int op = std::uniform_int_distribution<int>(0, 9)(rng);
    if (frames.size() < 3 || op == 0) {
      frames.push_back(next_frame);
      map.AddKeyframe(MakeKeyframe(next_frame++, kKeypoints, 0));
    } else if (points.size() < 5 || op == 1) {
      points.push_back(next_point);
      map.AddPoint(MakePoint(next_point++));
    } else if (op <= 5) {
      const point3d_t p = pick(points);
      if (!map.HasPoint(p)) continue;
      map.AddObservation(p, pick(frames),
                         std::uniform_int_distribution<int>(0, kKeypoints - 1)(rng));
    } else if (op == 6) {
      const point3d_t p = pick(points);
      if (map.HasPoint(p)) map.EraseObservation(p, pick(frames));
    } else if (op == 7) {
      const point3d_t p = pick(points);
      if (map.HasPoint(p)) map.ErasePoint(p);
    } else if (op == 8) {
      const point3d_t a = pick(points), b = pick(points);
      if (map.HasPoint(a) && map.HasPoint(b)) map.MergePoints(a, b);
    } else if (map.NumKeyframes() > 3 && step % 5 == 0) {
      const frame_t f = pick(frames);
      if (map.HasKeyframe(f)) {
        map.EraseKeyframe(f);
        frames.erase(std::find(frames.begin(), frames.end(), f));
      }
    }
    if (step % 50 == 0) check_all(step);
  }
  check_all(3000);
  // The test made a graph worth checking.
  int edges = 0;
  for (frame_t id : map.KeyframeIds()) edges += map.Covisible(id).size();
  EXPECT_GT(edges, 20);
}

TEST(Map, EraseKeyframeErasesOrphanPoints) {
  Map map(0);
  map.AddKeyframe(MakeKeyframe(0, 5, 0));
  map.AddKeyframe(MakeKeyframe(1, 5, 1));
  map.AddPoint(MakePoint(10));
  map.AddPoint(MakePoint(11));
  map.AddObservation(10, 0, 0);
  map.AddObservation(10, 1, 0);
  map.AddObservation(11, 1, 1);
  const auto erased = map.EraseKeyframe(1);
  ASSERT_EQ(erased.size(), 1u);
  EXPECT_EQ(erased[0], 11);
  EXPECT_TRUE(map.HasPoint(10));
  EXPECT_EQ(map.point(10).observations.size(), 1u);
  EXPECT_FALSE(map.HasKeyframe(1));
  EXPECT_THROW(map.keyframe(1), CheckError);
}

TEST(Map, MergeMovesObservations) {
  Map map(0);
  map.AddKeyframe(MakeKeyframe(0, 5, 0));
  map.AddKeyframe(MakeKeyframe(1, 5, 1));
  map.AddPoint(MakePoint(1));
  map.AddPoint(MakePoint(2));
  map.AddObservation(1, 0, 0);
  map.AddObservation(2, 1, 2);
  map.MergePoints(2, 1);
  EXPECT_FALSE(map.HasPoint(2));
  EXPECT_EQ(map.point(1).observations.size(), 2u);
  EXPECT_EQ(map.keyframe(1).point_ids[2], 1);
}

TEST(Map, DescriptorIsTheMedoid) {
  Map map(0);
  for (frame_t id : {0, 1, 2, 3}) map.AddKeyframe(MakeKeyframe(id, 1, id));
  // Two observations look alike (0x0F); the others are far from them and
  // from each other, so 0x0F has the least median distance.
  const uint8_t values[] = {0x00, 0x0F, 0xFF, 0x0F};
  for (frame_t id : {0, 1, 2, 3}) {
    auto features = std::make_shared<FrameFeatures>(*map.keyframe(id).features);
    features->descriptors.assign(kDescriptorBytes, values[id]);
    map.keyframe(id).features = features;
  }
  map.AddPoint(MakePoint(7));
  for (frame_t id : {0, 1, 2, 3}) map.AddObservation(7, id, 0);
  map.UpdateDescriptor(7);
  EXPECT_EQ(map.point(7).descriptor[0], 0x0F);
}

TEST(Map, NormalAndDepthRange) {
  Map map(0);
  Keyframe kf = MakeKeyframe(0, 1, 0);
  auto features = std::make_shared<FrameFeatures>(*kf.features);
  features->keypoints[0].octave = 1;
  kf.features = features;
  map.AddKeyframe(kf);
  map.AddPoint(MakePoint(3));
  map.AddObservation(3, 0, 0);
  const std::vector<double> scales = {1.0, 1.2, 1.44, 1.728};
  map.UpdateNormalAndDepth(3, scales);
  EXPECT_NEAR(map.point(3).max_distance, 5 * 1.2, 1e-9);
  EXPECT_NEAR(map.point(3).min_distance, 5 * 1.2 / 1.728, 1e-9);
  EXPECT_NEAR(map.point(3).normal.z(), 1.0, 1e-12);
}

}  // namespace
}  // namespace slamdb
