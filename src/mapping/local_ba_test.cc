#include "mapping/local_ba.h"

#include <map>
#include <random>

#include <gtest/gtest.h>

#include "mapping/mapping_test_util.h"

namespace slamdb {
namespace {

class LocalBaTest : public ::testing::Test {
 protected:
  void SetUp() override {
    world_ = test::MakeWorld();
    context_ = MappingContext::Create(world_.camera, world_.scale_factors);
    for (int i = 0; i < 6; ++i) {
      kfs_.push_back(test::MakeKeyframe(world_, i, test::PathPose(i)));
      truth_.Add(kfs_.back());
    }
    std::vector<const test::SyntheticKeyframe*> ptrs;
    for (const auto& kf : kfs_) ptrs.push_back(&kf);
    // World points seen by at least three keyframes.
    map_ = std::make_unique<Map>(test::MakeMapWithPoints(
        0, ptrs, world_, test::LabelsSeenAtLeast(kfs_, 3), &ids_));
  }

  std::vector<point3d_t> AllPoints() const {
    std::vector<point3d_t> ids;
    for (const auto& [pid, p] : map_->points()) ids.push_back(pid);
    std::sort(ids.begin(), ids.end());
    return ids;
  }

  // Moves the given keyframes by ~0.3 degrees / 3 cm and the given points by
  // ~5 cm (fixed seed).
  void Perturb(const std::vector<frame_t>& keyframes,
               const std::vector<point3d_t>& points) {
    std::mt19937_64 rng(3);
    std::normal_distribution<double> g(0.0, 1.0);
    for (frame_t id : keyframes) {
      Rigid3d& pose = map_->keyframe(id).cam_from_world;
      const Eigen::Vector3d axis(g(rng), g(rng), g(rng));
      const Eigen::Quaterniond dq(
          Eigen::AngleAxisd(0.3 * M_PI / 180, axis.normalized()));
      pose = Rigid3d(dq * pose.rotation,
                     pose.translation + 0.03 * Eigen::Vector3d(g(rng), g(rng), g(rng)));
    }
    for (point3d_t pid : points) {
      map_->point(pid).position +=
          0.05 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    }
  }

  // Mean center error of `keyframes` and mean error of `points`, after
  // scaling the map about keyframe 0's (exact) center by the best factor
  // when align_scale.
  std::pair<double, double> Errors(const std::vector<frame_t>& keyframes,
                                   const std::vector<point3d_t>& points,
                                   bool align_scale) const {
    const Eigen::Vector3d c0 = map_->keyframe(0).Center();
    double num = 0, den = 0;
    for (frame_t id : keyframes) {
      const Eigen::Vector3d c = map_->keyframe(id).Center() - c0;
      const Eigen::Vector3d t = kfs_[id].true_cam_from_world.Inverse().translation - c0;
      num += c.dot(t);
      den += c.squaredNorm();
    }
    const double s = align_scale && den > 0 ? num / den : 1.0;
    double pose_err = 0;
    for (frame_t id : keyframes) {
      const Eigen::Vector3d c = c0 + s * (map_->keyframe(id).Center() - c0);
      pose_err += (c - kfs_[id].true_cam_from_world.Inverse().translation).norm();
    }
    double point_err = 0;
    for (point3d_t pid : points) {
      const MapPoint& p = map_->point(pid);
      const Eigen::Vector3d x = c0 + s * (p.position - c0);
      point_err += (x - world_.points[truth_.LabelOf(p)]).norm();
    }
    return {pose_err / keyframes.size(), point_err / points.size()};
  }

  test::SyntheticWorld world_;
  MappingContext context_;
  std::vector<test::SyntheticKeyframe> kfs_;
  test::Truth truth_;
  IdSource ids_;
  std::unique_ptr<Map> map_;
};

TEST_F(LocalBaTest, WindowHasLocalFixedAndPoints) {
  const LocalWindow w = GatherLocalWindow(*map_, 5, context_, 3);
  ASSERT_EQ(w.local_keyframes.size(), 3u);
  EXPECT_EQ(w.local_keyframes[0], 5);
  for (frame_t f : w.fixed_keyframes) {
    EXPECT_EQ(std::count(w.local_keyframes.begin(), w.local_keyframes.end(), f),
              0);
  }
  EXPECT_EQ(w.local_keyframes.size() + w.fixed_keyframes.size(), 6u);
  const BundleAdjustmentProblem problem = BuildLocalProblem(*map_, w, 0);
  EXPECT_EQ(problem.points.size(), w.points.size());
  EXPECT_EQ(problem.fixed_pose_ids.size(), w.fixed_keyframes.size() +
                                               (std::count(w.local_keyframes.begin(),
                                                           w.local_keyframes.end(), 0)));
}

TEST_F(LocalBaTest, RecoversPerturbedPosesAndPointsWithTheGaugeFixed) {
  const std::vector<frame_t> moved = {1, 2, 3, 4, 5};
  const std::vector<point3d_t> points = AllPoints();
  Perturb(moved, points);
  const Rigid3d first = map_->keyframe(0).cam_from_world;
  const auto [pose_before, point_before] = Errors(moved, points, true);
  MapEditor editor(map_.get(), world_.scale_factors);
  LocalBundleAdjustmentOptions one;  // ORB-SLAM's window: only the gauge fixed.
  one.min_fixed_keyframes = 1;
  const LocalBundleAdjustmentSummary s =
      LocalBundleAdjust(5, /*gauge=*/0, context_, one, 3, &editor);
  ASSERT_TRUE(s.ran) << s.skipped_reason;
  EXPECT_EQ(s.num_fixed_keyframes, 1);
  EXPECT_EQ(s.num_free_keyframes, 5);
  const auto [pose_after, point_after] = Errors(moved, points, true);
  EXPECT_LT(pose_after, 0.25 * pose_before);
  EXPECT_LT(point_after, 0.25 * point_before);
  EXPECT_LT(s.final_cost, s.initial_cost);
  // The gauge keyframe did not move.
  EXPECT_EQ(map_->keyframe(0).cam_from_world.translation, first.translation);
  EXPECT_EQ(map_->keyframe(0).cam_from_world.rotation.coeffs(),
            first.rotation.coeffs());
  // The delta lists the moved poses and points.
  const MapDelta delta = editor.Finish();
  EXPECT_EQ(delta.keyframe_poses.size(), 5u);
  EXPECT_EQ(delta.upserted_points.size(), map_->NumPoints());
}

TEST_F(LocalBaTest, RecoversPerturbedPosesAndPointsWithTwoFixedKeyframes) {
  // Every keyframe is covisible, so only the gauge is fixed by the window;
  // with min_fixed_keyframes 2 the oldest local keyframe (1) is fixed with
  // it to hold the scale. With both at the truth no scale alignment is
  // needed: the free keyframes come back to the truth and the points to the
  // error the same adjustment reaches from the truth (their observations
  // are noisy).
  LocalBundleAdjustmentOptions two;
  two.min_fixed_keyframes = 2;
  const std::vector<frame_t> moved = {2, 3, 4, 5};
  const std::vector<point3d_t> points = AllPoints();
  const Map unperturbed = *map_;
  {
    MapEditor editor(map_.get(), world_.scale_factors);
    ASSERT_TRUE(LocalBundleAdjust(5, /*gauge=*/0, context_, two, 3, &editor).ran);
  }
  const double floor = Errors(moved, points, false).second;
  *map_ = unperturbed;

  Perturb(moved, points);
  const Rigid3d first = map_->keyframe(0).cam_from_world;
  const Rigid3d second = map_->keyframe(1).cam_from_world;
  const auto [pose_before, point_before] = Errors(moved, points, false);
  MapEditor editor(map_.get(), world_.scale_factors);
  const LocalBundleAdjustmentSummary s = LocalBundleAdjust(
      5, /*gauge=*/0, context_, two, 3, &editor);
  ASSERT_TRUE(s.ran) << s.skipped_reason;
  EXPECT_EQ(s.num_fixed_keyframes, 2);
  EXPECT_EQ(s.num_free_keyframes, 4);
  const auto [pose_after, point_after] = Errors(moved, points, false);
  EXPECT_LT(pose_after, 0.1 * pose_before);
  EXPECT_LT(point_after, 1.1 * floor);
  EXPECT_LT(floor, 0.75 * point_before);
  EXPECT_LT(s.final_cost, s.initial_cost);
  // The fixed keyframes did not move.
  EXPECT_EQ(map_->keyframe(0).cam_from_world.translation, first.translation);
  EXPECT_EQ(map_->keyframe(0).cam_from_world.rotation.coeffs(),
            first.rotation.coeffs());
  EXPECT_EQ(map_->keyframe(1).cam_from_world.translation, second.translation);
  // The delta lists the moved poses and points.
  const MapDelta delta = editor.Finish();
  EXPECT_EQ(delta.keyframe_poses.size(), 4u);
  EXPECT_EQ(delta.upserted_points.size(), map_->NumPoints());
}

// One fixed camera leaves the scale free: a window shrunk about it costs
// nothing more, and only a second fixed keyframe brings the scale back.
TEST_F(LocalBaTest, ASecondFixedKeyframeHoldsTheScale) {
  const std::vector<frame_t> free = {1, 2, 3, 4, 5};
  const std::vector<point3d_t> points = AllPoints();
  const auto shrink = [&](double s) {
    const Eigen::Vector3d c0 = map_->keyframe(0).Center();
    for (frame_t id : free) {
      Rigid3d& pose = map_->keyframe(id).cam_from_world;
      const Eigen::Vector3d c = c0 + s * (pose.Inverse().translation - c0);
      pose.translation = -(pose.rotation * c);
    }
    for (point3d_t pid : points) {
      Eigen::Vector3d& x = map_->point(pid).position;
      x = c0 + s * (x - c0);
    }
  };
  const auto mean_center_error = [&] {
    return Errors(free, points, /*align_scale=*/false).first;
  };
  const Map truth = *map_;
  for (int min_fixed : {1, 2}) {
    *map_ = truth;
    // Keyframe 1's centre is 0.5 of the way to 0's, as is every other one:
    // with keyframe 1 fixed at the truth, the adjustment must undo it.
    shrink(0.5);
    if (min_fixed == 2) map_->keyframe(1).cam_from_world = truth.keyframe(1).cam_from_world;
    const double before = mean_center_error();
    LocalBundleAdjustmentOptions options;
    options.min_fixed_keyframes = min_fixed;
    options.ba.max_iterations = 20;
    MapEditor editor(map_.get(), world_.scale_factors);
    const LocalBundleAdjustmentSummary s =
        LocalBundleAdjust(5, /*gauge=*/0, context_, options, 3, &editor);
    ASSERT_TRUE(s.ran) << s.skipped_reason;
    EXPECT_EQ(s.num_fixed_keyframes, min_fixed);
    const double after = mean_center_error();
    if (min_fixed == 1) {
      EXPECT_GT(after, 0.9 * before) << "nothing holds the scale";
    } else {
      EXPECT_LT(after, 0.05 * before);
    }
  }
}

// The global BA (after a loop or a merge): every keyframe free but the
// gauge, every point, nothing else fixed.
TEST_F(LocalBaTest, GlobalBundleAdjustmentFreesEveryKeyframeButTheGauge) {
  const std::vector<frame_t> moved = {1, 2, 3, 4, 5};
  const std::vector<point3d_t> points = AllPoints();
  Perturb(moved, points);
  const Rigid3d first = map_->keyframe(0).cam_from_world;
  const auto [pose_before, point_before] = Errors(moved, points, true);
  const LocalWindow whole = WholeMapWindow(*map_);
  EXPECT_EQ(whole.local_keyframes, (std::vector<frame_t>{0, 1, 2, 3, 4, 5}));
  EXPECT_TRUE(whole.fixed_keyframes.empty());
  EXPECT_EQ(whole.points, points);
  MapEditor editor(map_.get(), world_.scale_factors);
  BundleAdjustmentOptions options;
  options.max_iterations = 20;
  const LocalBundleAdjustmentSummary s =
      GlobalBundleAdjust(/*gauge=*/0, context_, options, 3, &editor);
  ASSERT_TRUE(s.ran) << s.skipped_reason;
  EXPECT_EQ(s.num_fixed_keyframes, 1);
  EXPECT_EQ(s.num_free_keyframes, 5);
  const auto [pose_after, point_after] = Errors(moved, points, true);
  EXPECT_LT(pose_after, 0.25 * pose_before);
  EXPECT_LT(point_after, 0.25 * point_before);
  EXPECT_EQ(map_->keyframe(0).cam_from_world.translation, first.translation);
  EXPECT_EQ(editor.Finish().keyframe_poses.size(), 5u);
}

TEST_F(LocalBaTest, FixedKeyframesHoldTheGauge) {
  // Three local keyframes; the others see their points and stay fixed at
  // the truth, so the free ones must come back to the truth itself, and the
  // points as close to it as their noisy observations allow: the error that
  // the same adjustment reaches when started from the truth.
  const LocalWindow w = GatherLocalWindow(*map_, 5, context_, 3);
  LocalBundleAdjustmentOptions options;
  options.max_local_keyframes = 3;
  const Map unperturbed = *map_;
  {
    MapEditor editor(map_.get(), world_.scale_factors);
    ASSERT_TRUE(
        LocalBundleAdjust(5, kInvalidFrameId, context_, options, 3, &editor).ran);
  }
  const double floor = Errors(w.local_keyframes, w.points, false).second;
  *map_ = unperturbed;

  Perturb(w.local_keyframes, w.points);
  std::map<frame_t, Rigid3d> fixed_before;
  for (frame_t f : w.fixed_keyframes) {
    fixed_before[f] = map_->keyframe(f).cam_from_world;
  }
  const auto [pose_before, point_before] =
      Errors(w.local_keyframes, w.points, false);
  MapEditor editor(map_.get(), world_.scale_factors);
  const LocalBundleAdjustmentSummary s =
      LocalBundleAdjust(5, kInvalidFrameId, context_, options, 3, &editor);
  ASSERT_TRUE(s.ran) << s.skipped_reason;
  EXPECT_EQ(s.num_free_keyframes, 3);
  const auto [pose_after, point_after] =
      Errors(w.local_keyframes, w.points, false);
  EXPECT_LT(pose_after, 0.1 * pose_before);
  EXPECT_LT(point_after, 1.1 * floor);
  EXPECT_LT(floor, 0.75 * point_before);
  for (const auto& [f, pose] : fixed_before) {
    EXPECT_EQ(map_->keyframe(f).cam_from_world.translation, pose.translation);
  }
}

TEST_F(LocalBaTest, ErasesOutlierObservations) {
  // Point a: seen by keyframes 0-3 and wrongly by a distractor keypoint of
  // keyframe 5. Point b: two observations, one of them wrong.
  const auto distractor_of = [&](int kf, int nth) {
    int seen = 0;
    for (size_t i = 0; i < kfs_[kf].truth.size(); ++i) {
      if (kfs_[kf].truth[i] < 0 && map_->keyframe(kf).point_ids[i] < 0 &&
          seen++ == nth) {
        return static_cast<int>(i);
      }
    }
    return -1;
  };
  point3d_t a = kInvalidPoint3dId, b = kInvalidPoint3dId;
  for (point3d_t pid : AllPoints()) {
    const auto& obs = map_->point(pid).observations;
    if (a < 0 && obs.size() == 4 && !obs.count(5) && obs.count(0)) a = pid;
  }
  ASSERT_NE(a, kInvalidPoint3dId);
  map_->AddObservation(a, 5, distractor_of(5, 0));
  // b: a point near a, observed at two unrelated distractor keypoints.
  MapPoint pb;
  pb.id = b = 99999;
  pb.position = map_->point(a).position + Eigen::Vector3d(0.3, 0.2, 0);
  map_->AddPoint(pb);
  map_->AddObservation(b, 4, distractor_of(4, 1));
  map_->AddObservation(b, 3, distractor_of(3, 2));
  MapEditor editor(map_.get(), world_.scale_factors);
  const LocalBundleAdjustmentSummary s = LocalBundleAdjust(
      5, 0, context_, LocalBundleAdjustmentOptions(), 3, &editor);
  ASSERT_TRUE(s.ran);
  EXPECT_GE(s.num_outliers, 2);
  ASSERT_TRUE(map_->HasPoint(a));
  EXPECT_FALSE(map_->point(a).observations.count(5));
  EXPECT_EQ(map_->point(a).observations.size(), 4u);
  EXPECT_FALSE(map_->HasPoint(b));
  const MapDelta delta = editor.Finish();
  EXPECT_TRUE(std::count(delta.erased_observations.begin(),
                         delta.erased_observations.end(),
                         std::make_pair(a, frame_t{5})));
  // b was in the map before, so it is reported culled.
  EXPECT_TRUE(std::count(delta.culled_points.begin(), delta.culled_points.end(),
                         b));
}

TEST_F(LocalBaTest, SkipsWithoutAFixedKeyframe) {
  // Every keyframe is local and no gauge is given: nothing holds the gauge,
  // and no local keyframe is fixed in its place.
  const Rigid3d before = map_->keyframe(3).cam_from_world;
  MapEditor editor(map_.get(), world_.scale_factors);
  const LocalBundleAdjustmentSummary s = LocalBundleAdjust(
      5, kInvalidFrameId, context_, LocalBundleAdjustmentOptions(), 3, &editor);
  EXPECT_FALSE(s.ran);
  EXPECT_EQ(s.skipped_reason, "no fixed keyframe");
  EXPECT_EQ(map_->keyframe(3).cam_from_world.translation, before.translation);
  EXPECT_TRUE(editor.Finish().empty());
}

}  // namespace
}  // namespace slamdb
