#include "estimators/pose_graph.h"

#include <gtest/gtest.h>

namespace slamdb {
namespace {

constexpr int kPoses = 60;

// Camera k of a circle of radius 5 m in the x-z plane, looking along the
// tangent (camera from world).
Sim3d TruePose(int k) {
  const double a = 2 * M_PI * k / kPoses;
  const Eigen::Vector3d centre(5 * std::cos(a), 0, 5 * std::sin(a));
  const Eigen::Quaterniond world_from_cam(Eigen::AngleAxisd(-a, Eigen::Vector3d::UnitY()));
  return Sim3d::FromRigid(Rigid3d(world_from_cam, centre).Inverse());
}

Eigen::Vector3d Centre(const Sim3d& cam_from_world) {
  return cam_from_world.Inverse().translation;
}

double RmsCentreError(const std::vector<Sim3d>& poses) {
  double sum = 0;
  for (int k = 0; k < kPoses; ++k) sum += (Centre(poses[k]) - Centre(TruePose(k))).squaredNorm();
  return std::sqrt(sum / kPoses);
}

// Odometry with a small error per step (scale 0.5%, 0.3 deg of yaw): the
// drifted poses and the odometry edges the drifted map holds.
void DriftedLoop(std::vector<Sim3d>* poses, std::vector<PoseGraphEdge>* edges) {
  Sim3d error;
  error.scale = 1.005;
  error.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * M_PI / 180, Eigen::Vector3d::UnitY()));
  poses->assign(1, TruePose(0));
  for (int k = 1; k < kPoses; ++k) {
    const Sim3d step = error * TruePose(k) * TruePose(k - 1).Inverse();
    poses->push_back(step * poses->back());
    edges->push_back({k, k - 1, step, 1.0});
  }
}

TEST(PoseGraphTest, ALoopEdgeUndoesMostOfTheDrift) {
  std::vector<Sim3d> poses;
  std::vector<PoseGraphEdge> edges;
  DriftedLoop(&poses, &edges);
  const double before = RmsCentreError(poses);
  // The loop: the last camera seen from the first as it really is.
  edges.push_back({kPoses - 1, 0, TruePose(kPoses - 1) * TruePose(0).Inverse(), 1.0});
  const PoseGraphSummary summary = OptimizePoseGraph(edges, {0}, PoseGraphOptions(), &poses);
  ASSERT_TRUE(summary.solved);
  EXPECT_LT(summary.final_cost, 0.01 * summary.initial_cost);
  const double after = RmsCentreError(poses);
  EXPECT_GT(before, 1.0);  // The premise: metres of drift.
  // Measured: 1.24 m -> 0.026 m.
  EXPECT_LT(after, before / 20) << "before " << before << " after " << after;
  // The fixed pose did not move; the last camera's scale is near 1 again.
  EXPECT_LT((Centre(poses[0]) - Centre(TruePose(0))).norm(), 1e-9);
  EXPECT_NEAR(poses[kPoses - 1].scale, 1.0, 0.05);
}

TEST(PoseGraphTest, ConsistentOdometryStaysPut) {
  std::vector<Sim3d> poses;
  std::vector<PoseGraphEdge> edges;
  DriftedLoop(&poses, &edges);
  const std::vector<Sim3d> initial = poses;
  const PoseGraphSummary summary = OptimizePoseGraph(edges, {0}, PoseGraphOptions(), &poses);
  ASSERT_TRUE(summary.solved);
  EXPECT_LT(summary.initial_cost, 1e-12);
  for (int k = 0; k < kPoses; ++k) {
    EXPECT_LT((Centre(poses[k]) - Centre(initial[k])).norm(), 1e-6) << k;
  }
}

TEST(PoseGraphTest, NoEdgesNothingSolved) {
  std::vector<Sim3d> poses(3);
  EXPECT_FALSE(OptimizePoseGraph({}, {0}, PoseGraphOptions(), &poses).solved);
}

}  // namespace
}  // namespace slamdb
