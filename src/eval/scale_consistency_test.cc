#include "eval/scale_consistency.h"

#include <gtest/gtest.h>

#include <cmath>

#include "eval/trajectory_eval.h"

namespace slamdb {
namespace {

// A smooth, non-planar path sampled at 10 Hz.
Eigen::Vector3d TruePosition(double t) {
  return Eigen::Vector3d(3 * std::cos(0.3 * t), 2 * std::sin(0.3 * t),
                         0.5 * t + 0.2 * std::sin(t));
}

// Ground truth and an estimate whose motion from pose `collapse_at` on is
// `collapse` times the true one (the rest an exact similarity copy).
std::vector<PositionPair> Trajectory(int n, int collapse_at = -1,
                                     double collapse = 1.0) {
  std::vector<PositionPair> pairs;
  Eigen::Vector3d est = Eigen::Vector3d(1, 2, 3);
  for (int k = 0; k < n; ++k) {
    PositionPair p;
    p.timestamp = 100 + 0.1 * k;
    p.ground_truth = TruePosition(p.timestamp);
    if (k > 0) {
      const double factor = collapse_at >= 0 && k >= collapse_at ? collapse : 1.0;
      est += 0.5 * factor * (p.ground_truth - TruePosition(p.timestamp - 0.1));
    }
    p.estimate = est;
    pairs.push_back(p);
  }
  return pairs;
}

TEST(ScaleConsistencyTest, ASimilarityCopyHasOneScaleAndNoDisplacementError) {
  const ScaleConsistency c =
      EvaluateScaleConsistency(Trajectory(400), ScaleConsistencyOptions());
  ASSERT_TRUE(c.gt_from_estimate.has_value());
  EXPECT_NEAR(c.gt_from_estimate->scale, 2.0, 1e-9);
  EXPECT_NEAR(*c.ate_rmse, 0, 1e-9);
  ASSERT_EQ(c.windows.size(), 4u);
  for (const WindowScale& w : c.windows) EXPECT_NEAR(*w.scale, 2.0, 1e-9);
  EXPECT_NEAR(*c.scale_ratio, 1.0, 1e-9);
  // Pairs 1 s (10 poses) apart: every pose but the last ten.
  EXPECT_EQ(c.stretches, 390u);
  EXPECT_NEAR(*c.displacement_rmse, 0, 1e-9);
  EXPECT_EQ(c.short_stretches, 0u);
  EXPECT_EQ(*c.short_stretch_share, 0.0);
}

TEST(ScaleConsistencyTest, AScaleCollapseShowsInWindowsAndStretches) {
  // From pose 200 on the estimate moves 5x less than before.
  const ScaleConsistency c = EvaluateScaleConsistency(
      Trajectory(400, 200, 0.2), ScaleConsistencyOptions());
  ASSERT_EQ(c.windows.size(), 4u);
  EXPECT_NEAR(*c.windows[0].scale, 2.0, 1e-9);
  EXPECT_NEAR(*c.windows[1].scale, 2.0, 1e-6);
  EXPECT_NEAR(*c.windows[2].scale, 10.0, 1e-6);
  EXPECT_NEAR(*c.windows[3].scale, 10.0, 1e-6);
  EXPECT_NEAR(*c.scale_ratio, 5.0, 1e-6);
  EXPECT_GT(*c.displacement_rmse, 0.1);
  // The global fit sits between the two scales, so the collapsed half's
  // stretches are short and the first half's are not.
  EXPECT_GT(*c.short_stretch_share, 0.4);
  EXPECT_LT(*c.short_stretch_share, 0.6);
}

TEST(ScaleConsistencyTest, AShortRemainderJoinsTheLastWindow) {
  ScaleConsistency c =
      EvaluateScaleConsistency(Trajectory(240), ScaleConsistencyOptions());
  ASSERT_EQ(c.windows.size(), 2u);
  EXPECT_EQ(c.windows[1].first, 100u);
  EXPECT_EQ(c.windows[1].poses, 140u);
  c = EvaluateScaleConsistency(Trajectory(250), ScaleConsistencyOptions());
  ASSERT_EQ(c.windows.size(), 3u);
  EXPECT_EQ(c.windows[2].poses, 50u);
}

TEST(ScaleConsistencyTest, AStillCameraHasNoWindowScaleAndNoShortStretches) {
  std::vector<PositionPair> pairs = Trajectory(300);
  // Poses 100-199 all at one place, in the estimate and the ground truth.
  for (int k = 100; k < 200; ++k) {
    pairs[k].estimate = pairs[99].estimate;
    pairs[k].ground_truth = pairs[99].ground_truth;
  }
  const ScaleConsistency c =
      EvaluateScaleConsistency(pairs, ScaleConsistencyOptions());
  ASSERT_EQ(c.windows.size(), 3u);
  EXPECT_FALSE(c.windows[1].scale.has_value());
  EXPECT_LT(c.counted_stretches, c.stretches);
  EXPECT_EQ(c.short_stretches, 0u);
}

TEST(ScaleConsistencyTest, TwoMapsOfTwoScalesLookPerfectPerMapButNotGlobally) {
  std::vector<GroundTruthPose> gt;
  std::vector<EvalPose> est;
  for (int k = 0; k < 300; ++k) {
    GroundTruthPose g;
    g.timestamp = 100 + 0.1 * k;
    g.world_from_cam.translation = TruePosition(g.timestamp);
    gt.push_back(g);
    EvalPose e;
    e.timestamp = g.timestamp;
    e.map_id = k < 150 ? 1 : 2;
    e.world_from_cam.translation = g.world_from_cam.translation * (k < 150 ? 1.0 : 3.0);
    est.push_back(e);
  }
  const TrajectoryEval r = EvaluateTrajectory(est, gt, TrajectoryEvalOptions());
  ASSERT_TRUE(r.ate.has_value());
  EXPECT_NEAR(r.ate->rmse, 0, 1e-9);
  ASSERT_TRUE(r.consistency.ate_rmse.has_value());
  EXPECT_GT(*r.consistency.ate_rmse, 0.1);
  ASSERT_TRUE(r.consistency.scale_ratio.has_value());
  EXPECT_GT(*r.consistency.scale_ratio, 2.5);
}

TEST(ScaleConsistencyTest, OptionsAreChecked) {
  ScaleConsistencyOptions o;
  EXPECT_TRUE(o.Check());
  o.window_poses = 2;
  EXPECT_FALSE(o.Check());
  o = ScaleConsistencyOptions();
  o.stretch_seconds = 0;
  EXPECT_FALSE(o.Check());
}

}  // namespace
}  // namespace slamdb
