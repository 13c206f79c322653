#include "eval/trajectory_eval.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace slamdb {
namespace {

// A smooth, non-planar ground-truth trajectory sampled at `rate_hz`.
std::vector<GroundTruthPose> MakeGroundTruth(int n, double rate_hz,
                                             double t0 = 10.0) {
  std::vector<GroundTruthPose> gt;
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 3).normalized();
  for (int k = 0; k < n; ++k) {
    const double t = t0 + k / rate_hz;
    GroundTruthPose p;
    p.timestamp = t;
    p.world_from_cam =
        Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(0.2 * t, axis)),
                Eigen::Vector3d(3 * std::cos(0.3 * t), 2 * std::sin(0.3 * t),
                                0.5 * t + 0.2 * std::sin(t)));
    gt.push_back(p);
  }
  return gt;
}

Sim3d MakeSim3(double scale, double angle, const Eigen::Vector3d& axis,
               const Eigen::Vector3d& translation) {
  Sim3d s;
  s.scale = scale;
  s.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis.normalized()));
  s.translation = translation;
  return s;
}

// The pose of the same camera in a world changed by `s` (new_from_old).
Rigid3d TransformPose(const Sim3d& s, const Rigid3d& world_from_cam) {
  return Rigid3d(s.rotation * world_from_cam.rotation,
                 s * world_from_cam.translation);
}

std::vector<EvalPose> EstimateFrom(const std::vector<GroundTruthPose>& gt,
                                   const Sim3d& est_from_gt, map_t map_id = 0) {
  std::vector<EvalPose> est;
  for (const GroundTruthPose& g : gt) {
    EvalPose p;
    p.timestamp = g.timestamp;
    p.world_from_cam = TransformPose(est_from_gt, g.world_from_cam);
    p.map_id = map_id;
    est.push_back(p);
  }
  return est;
}

TEST(ComputeErrorStats, KnownValues) {
  EXPECT_FALSE(ComputeErrorStats({}).has_value());
  const std::optional<ErrorStats> even = ComputeErrorStats({3, 1, 2, 4});
  ASSERT_TRUE(even.has_value());
  EXPECT_EQ(even->count, 4u);
  EXPECT_DOUBLE_EQ(even->rmse, std::sqrt(30.0 / 4));
  EXPECT_DOUBLE_EQ(even->mean, 2.5);
  EXPECT_DOUBLE_EQ(even->median, 2.5);
  EXPECT_DOUBLE_EQ(even->max, 4);
  EXPECT_DOUBLE_EQ(ComputeErrorStats({5, 1, 2})->median, 2);
}

TEST(EvaluateTrajectory, ExactSim3CopyHasZeroErrorAndInverseScale) {
  const std::vector<GroundTruthPose> gt = MakeGroundTruth(300, 30);
  const Sim3d est_from_gt = MakeSim3(0.25, 1.2, {1, -1, 0.5}, {4, -2, 7});
  const TrajectoryEval r = EvaluateTrajectory(EstimateFrom(gt, est_from_gt), gt,
                                              TrajectoryEvalOptions());
  EXPECT_EQ(r.poses, 300u);
  EXPECT_EQ(r.matched, 300u);
  ASSERT_TRUE(r.ate.has_value());
  EXPECT_LT(r.ate->max, 1e-9);
  ASSERT_TRUE(r.scale.has_value());
  EXPECT_NEAR(*r.scale, 4.0, 1e-9);
  // Relative motions agree once the scale is applied.
  ASSERT_TRUE(r.rpe.has_value());
  EXPECT_LT(r.rpe->trans_rmse, 1e-9);
  EXPECT_LT(r.rpe->rot_rmse_deg, 1e-6);
  // 30 Hz, delta 1 s: every pose but the last 30 starts a pair.
  EXPECT_EQ(r.rpe->pairs, 270u);
  EXPECT_FALSE(r.ate_recovered.has_value());

  // SE(3) alignment cannot absorb the scale: large error, scale 1.
  TrajectoryEvalOptions se3;
  se3.alignment = AlignmentType::kSE3;
  const TrajectoryEval rigid =
      EvaluateTrajectory(EstimateFrom(gt, est_from_gt), gt, se3);
  ASSERT_TRUE(rigid.ate.has_value());
  EXPECT_EQ(*rigid.scale, 1.0);
  EXPECT_GT(rigid.ate->rmse, 0.5);
}

TEST(EvaluateTrajectory, GaussianNoiseGivesAteOfSigmaSqrt3) {
  const int n = 3000;
  const double sigma = 0.05;
  const std::vector<GroundTruthPose> gt = MakeGroundTruth(n, 30);
  const Sim3d est_from_gt = MakeSim3(2.5, -0.7, {0.2, 1, -0.3}, {-1, 5, 2});
  std::vector<EvalPose> est = EstimateFrom(gt, est_from_gt);
  std::mt19937 rng(1234);
  std::normal_distribution<double> noise(0.0, sigma);
  for (size_t k = 0; k < est.size(); ++k) {
    // Noise of sigma in ground-truth units, then mapped into the estimate.
    const Eigen::Vector3d noisy =
        gt[k].world_from_cam.translation +
        Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    est[k].world_from_cam.translation = est_from_gt * noisy;
  }
  const TrajectoryEval r = EvaluateTrajectory(est, gt, TrajectoryEvalOptions());
  ASSERT_TRUE(r.ate.has_value());
  EXPECT_EQ(r.ate->count, static_cast<size_t>(n));
  // RMSE^2 / sigma^2 is chi^2 with 3n - 7 degrees of freedom (7 fitted
  // parameters) divided by n: mean (3n - 7) / n, standard deviation
  // sqrt(2 (3n - 7)) / n. Allow four standard deviations.
  const double ratio = r.ate->rmse * r.ate->rmse / (sigma * sigma);
  const double dof = 3.0 * n - 7;
  EXPECT_NEAR(ratio, dof / n, 4 * std::sqrt(2 * dof) / n);
  // Mean error of a 3-D Gaussian (Maxwell): 2 sigma sqrt(2 / pi).
  EXPECT_NEAR(r.ate->mean, 2 * sigma * std::sqrt(2 / M_PI), 0.05 * sigma);
  EXPECT_NEAR(*r.scale, 1 / est_from_gt.scale, 1e-3 / est_from_gt.scale);
}

TEST(EvaluateTrajectory, MissingFramesAndTimeOffsets) {
  const std::vector<GroundTruthPose> gt = MakeGroundTruth(200, 20);
  const Sim3d est_from_gt = MakeSim3(0.5, 0.3, {0, 0, 1}, {1, 2, 3});
  std::vector<EvalPose> all = EstimateFrom(gt, est_from_gt);

  // Every third frame missing from the estimate, one gap missing from the
  // ground truth.
  std::vector<EvalPose> est;
  for (size_t k = 0; k < all.size(); ++k) {
    if (k % 3 != 0) est.push_back(all[k]);
  }
  std::vector<GroundTruthPose> gt_gappy;
  for (size_t k = 0; k < gt.size(); ++k) {
    if (k < 50 || k >= 70) gt_gappy.push_back(gt[k]);
  }
  size_t expected = 0;
  for (size_t k = 0; k < gt.size(); ++k)
    expected += (k % 3 != 0) && (k < 50 || k >= 70);
  const TrajectoryEval r =
      EvaluateTrajectory(est, gt_gappy, TrajectoryEvalOptions());
  EXPECT_EQ(r.poses, est.size());
  EXPECT_EQ(r.matched, expected);
  ASSERT_TRUE(r.ate.has_value());
  EXPECT_EQ(r.ate->count, expected);
  EXPECT_LT(r.ate->max, 1e-9);

  // Offsets: 0.015 s is associated (0.035 s from the next 20 Hz frame), 0.022
  // s is beyond the default 0.02 s from both neighbours (0.022 and 0.028 s).
  for (const double offset : {0.015, 0.022}) {
    std::vector<EvalPose> shifted = all;
    for (EvalPose& p : shifted) p.timestamp += offset;
    const TrajectoryEval s =
        EvaluateTrajectory(shifted, gt, TrajectoryEvalOptions());
    if (offset < 0.02) {
      EXPECT_EQ(s.matched, all.size());
      ASSERT_TRUE(s.ate.has_value());
      EXPECT_LT(s.ate->max, 1e-9);
    } else {
      EXPECT_EQ(s.matched, 0u);
      EXPECT_FALSE(s.ate.has_value());
      EXPECT_FALSE(s.scale.has_value());
      ASSERT_EQ(s.maps.size(), 1u);
      EXPECT_FALSE(s.maps[0].gt_from_estimate.has_value());
      // A tolerance of 0.025 s associates each with its own frame again.
      TrajectoryEvalOptions loose;
      loose.max_time_difference = 0.025;
      EXPECT_EQ(EvaluateTrajectory(shifted, gt, loose).matched, all.size());
    }
  }
}

TEST(EvaluateTrajectory, EachMapIsAlignedOnItsOwn) {
  const std::vector<GroundTruthPose> gt = MakeGroundTruth(400, 30);
  const Sim3d a = MakeSim3(0.5, 0.4, {1, 0, 0}, {1, 0, 0});
  const Sim3d b = MakeSim3(3.0, -2.0, {0, 1, 1}, {-5, 2, 8});
  const std::vector<EvalPose> in_a = EstimateFrom(gt, a, 1);
  const std::vector<EvalPose> in_b = EstimateFrom(gt, b, 2);
  std::vector<EvalPose> est;
  for (size_t k = 0; k < gt.size(); ++k) {
    if (k < 200) {
      est.push_back(in_a[k]);
    } else if (k < 398) {
      est.push_back(in_b[k]);
    } else {
      EvalPose p = in_b[k];  // Two poses of a third map: too few to align.
      p.map_id = 7;
      est.push_back(p);
    }
  }
  const TrajectoryEval r = EvaluateTrajectory(est, gt, TrajectoryEvalOptions());
  ASSERT_EQ(r.maps.size(), 3u);
  EXPECT_EQ(r.maps[0].map_id, 1);
  EXPECT_EQ(r.maps[1].map_id, 2);
  EXPECT_EQ(r.maps[2].map_id, 7);
  EXPECT_EQ(r.maps[0].matched, 200u);
  EXPECT_EQ(r.maps[1].matched, 198u);
  EXPECT_EQ(r.maps[2].matched, 2u);
  ASSERT_TRUE(r.maps[0].gt_from_estimate && r.maps[1].gt_from_estimate);
  EXPECT_NEAR(r.maps[0].gt_from_estimate->scale, 2.0, 1e-9);
  EXPECT_NEAR(r.maps[1].gt_from_estimate->scale, 1 / 3.0, 1e-9);
  EXPECT_LT(r.maps[0].gt_from_estimate->rotation.angularDistance(
                a.rotation.conjugate()),
            1e-9);
  EXPECT_LT(r.maps[1].gt_from_estimate->rotation.angularDistance(
                b.rotation.conjugate()),
            1e-9);
  EXPECT_LT(r.maps[0].ate->max, 1e-9);
  EXPECT_LT(r.maps[1].ate->max, 1e-9);
  EXPECT_FALSE(r.maps[2].gt_from_estimate.has_value());
  EXPECT_FALSE(r.maps[2].ate.has_value());
  EXPECT_EQ(r.matched, 400u);
  ASSERT_TRUE(r.ate.has_value());
  EXPECT_EQ(r.ate->count, 398u);
  EXPECT_LT(r.ate->max, 1e-9);
  EXPECT_NEAR(*r.scale, 2.0, 1e-9);  // Map 1 has the most matched poses.
  // RPE pairs stay inside a map: 200 - 30 and 198 - 30.
  ASSERT_TRUE(r.rpe.has_value());
  EXPECT_EQ(r.rpe->pairs, 170u + 168u);
  EXPECT_LT(r.rpe->trans_rmse, 1e-9);
  for (const MatchedPose& m : r.matches) {
    EXPECT_EQ(m.ate_error.has_value(), m.map_id != 7);
  }

  // The same poses as one map cannot be fitted by one Sim(3).
  std::vector<EvalPose> merged = est;
  for (EvalPose& p : merged) p.map_id = 1;
  EXPECT_GT(EvaluateTrajectory(merged, gt, TrajectoryEvalOptions()).ate->rmse,
            0.5);
}

TEST(EvaluateTrajectory, RecoveredFramesHaveTheirOwnAte) {
  const int n = 2000;
  const double sigma = 0.02;
  const std::vector<GroundTruthPose> gt = MakeGroundTruth(n, 30);
  std::vector<EvalPose> est = EstimateFrom(gt, Sim3d());
  std::mt19937 rng(99);
  std::normal_distribution<double> noise(0.0, sigma);
  // Ten recovered frames carry noise, the tracked ones are exact: the fit is
  // barely moved (by ~sigma sqrt(10) / n), so the recovered RMSE is the RMS
  // of the noise added to them.
  double noise_sq = 0;
  int recovered = 0;
  for (int k = 100; k < n; k += 190) {
    const Eigen::Vector3d d(noise(rng), noise(rng), noise(rng));
    est[k].world_from_cam.translation += d;
    est[k].status = FrameStatus::kRecovered;
    noise_sq += d.squaredNorm();
    ++recovered;
  }
  const TrajectoryEval r = EvaluateTrajectory(est, gt, TrajectoryEvalOptions());
  ASSERT_TRUE(r.ate_recovered.has_value());
  EXPECT_EQ(r.ate_recovered->count, static_cast<size_t>(recovered));
  EXPECT_NEAR(r.ate_recovered->rmse, std::sqrt(noise_sq / recovered),
              0.01 * sigma);
  ASSERT_TRUE(r.ate.has_value());
  EXPECT_EQ(r.ate->count, static_cast<size_t>(n));
  EXPECT_LT(r.ate->rmse, r.ate_recovered->rmse / 10);
}

TEST(EvaluateTrajectory, RpeOfConstantTranslationDrift) {
  // 10 Hz; the estimate drifts by u metres per second on top of the true
  // motion, rotations exact. SE(3) alignment keeps the scale at 1, so every
  // 1 s pair is off by exactly |u| * 1 s and not rotated.
  const std::vector<GroundTruthPose> gt = MakeGroundTruth(120, 10);
  const Eigen::Vector3d u(0.03, -0.04, 0.12);  // |u| = 0.13 m/s.
  std::vector<EvalPose> est = EstimateFrom(gt, Sim3d());
  for (EvalPose& p : est)
    p.world_from_cam.translation += u * (p.timestamp - gt[0].timestamp);
  TrajectoryEvalOptions options;
  options.alignment = AlignmentType::kSE3;
  const TrajectoryEval r = EvaluateTrajectory(est, gt, options);
  ASSERT_TRUE(r.rpe.has_value());
  EXPECT_EQ(r.rpe->pairs, 110u);
  EXPECT_NEAR(r.rpe->trans_rmse, 0.13, 1e-9);
  EXPECT_LT(r.rpe->rot_rmse_deg, 1e-6);

  // A 2 s delta doubles the error; a gap in the estimate (frames of seconds
  // 5 to 8 missing) removes the pairs that would span it.
  options.rpe_delta = 2.0;
  EXPECT_NEAR(EvaluateTrajectory(est, gt, options).rpe->trans_rmse, 0.26, 1e-9);
  options.rpe_delta = 1.0;
  std::vector<EvalPose> gappy;
  for (const EvalPose& p : est) {
    const double t = p.timestamp - gt[0].timestamp;
    if (t < 4.95 || t > 8.05) gappy.push_back(p);
  }
  // Frames 0..49 and 81..119: (50 - 10) + (39 - 10) pairs.
  const TrajectoryEval g = EvaluateTrajectory(gappy, gt, options);
  ASSERT_EQ(g.matched, 89u);
  EXPECT_EQ(g.rpe->pairs, 40u + 29u);
  EXPECT_NEAR(g.rpe->trans_rmse, 0.13, 1e-9);
}

TEST(EvaluateTrajectory, RpeOfConstantRotationDrift) {
  // Constant true orientation; the estimate turns at omega rad/s about z in
  // the camera frame, positions exact: each 1 s pair is off by omega * 1 s.
  std::vector<GroundTruthPose> gt = MakeGroundTruth(90, 30);
  const Eigen::Quaterniond fixed(
      Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, 1, 0).normalized()));
  for (GroundTruthPose& g : gt) g.world_from_cam.rotation = fixed;
  const double omega = 0.05;
  std::vector<EvalPose> est = EstimateFrom(gt, Sim3d());
  for (EvalPose& p : est) {
    const double t = p.timestamp - gt[0].timestamp;
    p.world_from_cam.rotation =
        fixed * Eigen::Quaterniond(
                    Eigen::AngleAxisd(omega * t, Eigen::Vector3d::UnitZ()));
  }
  const TrajectoryEval r = EvaluateTrajectory(est, gt, TrajectoryEvalOptions());
  ASSERT_TRUE(r.rpe.has_value());
  EXPECT_EQ(r.rpe->pairs, 60u);
  EXPECT_NEAR(r.rpe->rot_rmse_deg, omega * 180 / M_PI, 1e-7);
  EXPECT_NEAR(*r.scale, 1.0, 1e-9);
}

TEST(ComputeTcr, DouEtAlDefinitions) {
  using S = FrameStatus;
  const TcrStats t =
      ComputeTcr({S::kTracked, S::kTracked, S::kLost, S::kRecovered,
                  S::kUnrecoverable, S::kTracked, S::kRecovered, S::kLost});
  EXPECT_EQ(t.frames, 8);
  EXPECT_EQ(t.tracked, 3);
  EXPECT_EQ(t.recovered, 2);
  EXPECT_DOUBLE_EQ(*t.online_tcr, 3.0 / 8);
  EXPECT_DOUBLE_EQ(*t.overall_tcr, 5.0 / 8);
  const TcrStats none = ComputeTcr({});
  EXPECT_FALSE(none.online_tcr.has_value());
  EXPECT_FALSE(none.overall_tcr.has_value());
}

TEST(TrajectoryEvalOptions, Check) {
  TrajectoryEvalOptions o;
  EXPECT_TRUE(o.Check());
  o.max_time_difference = 0;
  EXPECT_FALSE(o.Check());
  o = TrajectoryEvalOptions();
  o.rpe_delta = -1;
  EXPECT_FALSE(o.Check());
  o.rpe_delta = std::nan("");
  EXPECT_FALSE(o.Check());
}

}  // namespace
}  // namespace slamdb
