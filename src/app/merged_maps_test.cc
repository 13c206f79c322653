#include "app/merged_maps.h"

#include <gtest/gtest.h>

namespace slamdb {
namespace {

Sim3d MakeSim3(double scale, double angle, const Eigen::Vector3d& t) {
  Sim3d s;
  s.scale = scale;
  s.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d(1, 2, 0).normalized()));
  s.translation = t;
  return s;
}

TEST(MergedMapsTest, RowsOfAMergedMapGoToItsSurvivorThroughTheChain) {
  MergedMaps merged;
  MutexLock lock(&merged.mutex());
  const Sim3d s21 = MakeSim3(2.0, 0.3, {1, 0, 0});  // Map 2 into map 1.
  const Sim3d s10 = MakeSim3(0.5, -0.7, {0, 3, 1});  // Then map 1 into map 0.
  EXPECT_EQ(merged.Survivor(2).first, 2);
  merged.Add(2, 1, s21);
  merged.Add(1, 0, s10);
  const auto [survivor, moved] = merged.Survivor(2);
  EXPECT_EQ(survivor, 0);
  const Eigen::Vector3d x(0.3, -1, 4);
  EXPECT_LT((moved * x - s10 * (s21 * x)).norm(), 1e-12);
  EXPECT_EQ(merged.Survivor(5).first, 5);

  // A frame record of map 2: same camera, in map 0's world and scale.
  FrameRecord record;
  record.map_id = 2;
  const Rigid3d pose(Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ())),
                     Eigen::Vector3d(0.1, 0.2, 0.3));
  record.cam_from_world = pose;
  record.rough_cam_from_world = pose;
  merged.MoveToSurvivor(&record);
  EXPECT_EQ(record.map_id, 0);
  const double scale = s10.scale * s21.scale;
  EXPECT_LT((*record.cam_from_world * (moved * x) - scale * (pose * x)).norm(), 1e-9);
  EXPECT_LT((*record.rough_cam_from_world * (moved * x) - scale * (pose * x)).norm(), 1e-9);

  // A lost frame (no map) stays as it is.
  FrameRecord lost;
  lost.rough_cam_from_world = pose;
  merged.MoveToSurvivor(&lost);
  EXPECT_EQ(lost.map_id, kInvalidMapId);
  EXPECT_EQ(lost.rough_cam_from_world->translation, pose.translation);
}

}  // namespace
}  // namespace slamdb
