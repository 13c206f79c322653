#include "tracking/initializer.h"

#include <algorithm>
#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "tracking/tracking_test_util.h"

namespace slamdb {
namespace {

class InitializerTest : public ::testing::Test {
 protected:
  InitializerTest()
      : world_(test::MakeWorld(2500)),
        camera_(test::TestCamera(), test::TestScaleFactors()) {}

  test::SyntheticFrame Render(const Rigid3d& pose, frame_t id,
                              double pixel_sigma = 0.5) {
    test::RenderOptions options;
    options.pixel_sigma = pixel_sigma;
    return test::RenderFrame(world_, pose, id, 0.1 * id, options);
  }

  test::SyntheticWorld world_;
  TrackingCamera camera_;
  IdSource ids_;
};

TEST_F(InitializerTest, TranslatingCameraInitializes) {
  MonocularInitializer initializer(InitializerOptions(), &camera_);
  std::vector<test::SyntheticFrame> frames;
  std::optional<InitializationAttempt> success;
  for (frame_t i = 0; i < 30 && !success; ++i) {
    frames.push_back(Render(test::LookingForward({0.02 * i, 0, 0}), i));
    InitializationAttempt attempt = initializer.Process(frames.back().frame, &ids_);
    if (i == 0) {
      EXPECT_EQ(attempt.reason, FailureReason::kNotInitialized);
      EXPECT_EQ(attempt.reference_matches.other_frame_id, kInvalidFrameId);
    } else if (!attempt.success) {
      EXPECT_EQ(attempt.reason, FailureReason::kNoParallax) << "frame " << i;
      EXPECT_EQ(attempt.reference_matches.other_frame_id, 0);
      EXPECT_GE(attempt.reference_matches.pairs.size(), 100u);
    }
    if (attempt.success) success = std::move(attempt);
  }
  ASSERT_TRUE(success.has_value());
  const test::SyntheticFrame& cur = frames.back();
  EXPECT_GE(cur.frame.id, 3);
  EXPECT_FALSE(initializer.HasReference());
  EXPECT_EQ(success->reference_frame_id, 0);
  const Map& map = *success->map;
  EXPECT_EQ(map.id(), 0);
  ASSERT_EQ(map.NumKeyframes(), 2u);
  EXPECT_GE(map.NumPoints(), 100u);

  // Reference at the identity, the current camera moved along +x.
  const Keyframe& ref = map.keyframe(0);
  EXPECT_LT(ref.cam_from_world.translation.norm(), 1e-12);
  const Eigen::Vector3d center = map.keyframe(cur.frame.id).Center();
  const Eigen::Vector3d true_center = cur.cam_from_world.Inverse().translation;
  EXPECT_GT(center.normalized().dot(true_center.normalized()), std::cos(3 * M_PI / 180));
  EXPECT_LT(RotationAngleDeg(map.keyframe(cur.frame.id).cam_from_world.rotation,
                             cur.cam_from_world.rotation), 0.5);

  // Median depth 1 in the reference; points at the true positions up to
  // one scale (the median ratio of distances from the reference camera).
  std::vector<double> depths, ratios;
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> pairs;
  for (const auto& [id, point] : map.points()) {
    depths.push_back(point.position.z());
    ASSERT_EQ(point.observations.size(), 2u);
    const int kp = point.observations.at(0);
    const int world_index = frames[0].point_of_keypoint[kp];
    ASSERT_GE(world_index, 0) << "a distractor became a map point";
    pairs.emplace_back(point.position, world_.points[world_index]);
    ratios.push_back(point.position.norm() / world_.points[world_index].norm());
    EXPECT_GT(point.max_distance, point.min_distance);
  }
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
  const double scale = ratios[ratios.size() / 2];
  // Relative errors, and the same over what the pixel noise explains: a
  // depth uncertainty of z * sigma * sqrt(2) / (f * baseline) (octave 0).
  std::vector<double> errors, normalized;
  const double baseline = true_center.norm();
  for (const auto& [estimated, truth] : pairs) {
    const double error = (estimated - scale * truth).norm() / estimated.norm();
    errors.push_back(error);
    normalized.push_back(error / (truth.z() * 0.5 * std::sqrt(2.0) / (450 * baseline)));
  }
  std::nth_element(normalized.begin(), normalized.begin() + normalized.size() / 2,
                   normalized.end());
  EXPECT_LT(normalized[normalized.size() / 2], 1.0);
  // The baseline agrees with that scale.
  EXPECT_NEAR(center.norm() / true_center.norm(), scale, 0.1 * scale);
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  EXPECT_NEAR(depths[depths.size() / 2], 1.0, 1e-9);
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  EXPECT_LT(errors[errors.size() / 2], 0.1);
  // The attempt's per-keypoint points agree with the map's keyframe.
  EXPECT_EQ(success->point_ids, map.keyframe(cur.frame.id).point_ids);
}

TEST_F(InitializerTest, StandbyNeverInitializes) {
  MonocularInitializer initializer(InitializerOptions(), &camera_);
  int no_parallax = 0;
  for (frame_t i = 0; i < 40; ++i) {
    const InitializationAttempt attempt = initializer.Process(
        Render(test::LookingForward({0, 0, 0}), i, /*pixel_sigma=*/0.3).frame,
        &ids_);
    ASSERT_FALSE(attempt.success) << "frame " << i;
    if (i > 0) {
      EXPECT_EQ(attempt.reason, FailureReason::kNoParallax) << "frame " << i;
      EXPECT_FALSE(attempt.two_view.has_value());  // Standby: not even tried.
    }
    no_parallax += attempt.reason == FailureReason::kNoParallax;
  }
  EXPECT_EQ(no_parallax, 39);
  EXPECT_EQ(initializer.ReferenceId(), 0);  // Kept all along.
}

TEST_F(InitializerTest, StandbyWithoutShortcutIsNoParallaxToo) {
  // The two-view initializer itself must not invent a map from jitter.
  InitializerOptions options;
  options.standby_disparity_px = 0;
  MonocularInitializer initializer(options, &camera_);
  for (frame_t i = 0; i < 20; ++i) {
    const InitializationAttempt attempt = initializer.Process(
        Render(test::LookingForward({0, 0, 0}), i, /*pixel_sigma=*/0.3).frame,
        &ids_);
    ASSERT_FALSE(attempt.success) << "frame " << i;
    if (i == 0) continue;
    ASSERT_TRUE(attempt.two_view.has_value());
    const TwoViewResult& tv = *attempt.two_view;
    EXPECT_EQ(attempt.reason, FailureReason::kNoParallax)
        << "frame " << i << ": " << TwoViewFailureName(tv.failure) << " "
        << TwoViewModelName(tv.model) << " consistent " << tv.best_num_consistent
        << " parallax " << tv.parallax_deg;
  }
}

TEST_F(InitializerTest, PureRotationNeverInitializes) {
  MonocularInitializer initializer(InitializerOptions(), &camera_);
  int no_parallax = 0;
  for (frame_t i = 0; i < 40; ++i) {
    const InitializationAttempt attempt = initializer.Process(
        Render(test::LookingForward({0, 0, 0}, 0.5 * i, 0.2 * i), i).frame, &ids_);
    ASSERT_FALSE(attempt.success) << "frame " << i;
    no_parallax += attempt.reason == FailureReason::kNoParallax;
  }
  EXPECT_GE(no_parallax, 30);
}

TEST_F(InitializerTest, FrameReasons) {
  MonocularInitializer initializer(InitializerOptions(), &camera_);
  // Too few keypoints for a reference.
  test::RenderOptions sparse;
  sparse.num_distractors = 50;
  const test::SyntheticFrame few =
      test::RenderFrame(test::SyntheticWorld(), Rigid3d(), 0, 0, sparse);
  EXPECT_EQ(initializer.Process(few.frame, &ids_).reason,
            FailureReason::kTooFewFeatures);
  EXPECT_FALSE(initializer.HasReference());
  EXPECT_EQ(initializer.Process(Render(Rigid3d(), 1).frame, &ids_).reason,
            FailureReason::kNotInitialized);
  EXPECT_EQ(initializer.ReferenceId(), 1);
  // A frame unlike the reference becomes the new reference.
  const InitializationAttempt garbage =
      initializer.Process(test::GarbageFrame(2, 0.2).frame, &ids_);
  EXPECT_EQ(garbage.reason, FailureReason::kTooFewMatches);
  EXPECT_EQ(garbage.reference_matches.other_frame_id, 1);
  EXPECT_LT(garbage.reference_matches.pairs.size(), 100u);
  EXPECT_EQ(initializer.ReferenceId(), 2);
  // No ids were drawn by failures.
  EXPECT_EQ(ids_.NewMapId(), 0);
  EXPECT_EQ(ids_.NewPointId(), 0);
}

TEST_F(InitializerTest, MatchesThatFitNoModelReplaceTheReference) {
  MonocularInitializer initializer(InitializerOptions(), &camera_);
  const test::SyntheticFrame ref = Render(test::LookingForward({0, 0, 0}), 0);
  initializer.Process(ref.frame, &ids_);
  ASSERT_EQ(initializer.ReferenceId(), 0);
  // The reference's keypoints, each moved at random by up to 80 px (inside
  // the matcher's window): their descriptors still match, their geometry
  // fits neither a homography nor a fundamental matrix.
  auto moved = std::make_shared<FrameFeatures>(*ref.frame.features);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> offset(-80, 80);
  for (Keypoint& kp : moved->keypoints) {
    kp.u += offset(rng);
    kp.v += offset(rng);
  }
  Frame scrambled = ref.frame;
  scrambled.id = 1;
  scrambled.features = moved;
  const InitializationAttempt attempt = initializer.Process(scrambled, &ids_);
  EXPECT_FALSE(attempt.success);
  EXPECT_GE(attempt.reference_matches.pairs.size(), 100u);  // Enough matches ...
  ASSERT_TRUE(attempt.two_view.has_value());
  EXPECT_LT(std::max(attempt.two_view->num_homography_inliers,
                     attempt.two_view->num_fundamental_inliers),
            100);                                           // ... that fit nothing.
  EXPECT_EQ(initializer.ReferenceId(), 1);
  // Without the rule the stale reference stays.
  InitializerOptions keep;
  keep.min_model_inliers = 0;
  MonocularInitializer kept(keep, &camera_);
  kept.Process(ref.frame, &ids_);
  kept.Process(scrambled, &ids_);
  EXPECT_EQ(kept.ReferenceId(), 0);
}

TEST_F(InitializerTest, BuildInitialMapNeedsEnoughPoints) {
  const test::SyntheticFrame a = Render(test::LookingForward({0, 0, 0}), 0);
  const test::SyntheticFrame b = Render(test::LookingForward({0.3, 0, 0}), 1);
  TwoViewReconstruction rec;
  rec.reference_id = 0;
  rec.reference = a.frame.features;
  rec.current_id = 1;
  rec.current = b.frame.features;
  rec.cam_from_world = b.cam_from_world;
  for (int j = 0; j < static_cast<int>(b.point_of_keypoint.size()); ++j) {
    const int p = b.point_of_keypoint[j];
    if (p < 0) continue;
    auto it = std::find(a.point_of_keypoint.begin(), a.point_of_keypoint.end(), p);
    if (it == a.point_of_keypoint.end()) continue;
    rec.matches.emplace_back(static_cast<int>(it - a.point_of_keypoint.begin()), j);
    rec.points.push_back(world_.points[p]);
  }
  ASSERT_GT(rec.matches.size(), 300u);
  InitializerOptions options;
  options.min_points = static_cast<int>(rec.matches.size()) + 1;
  EXPECT_FALSE(BuildInitialMap(rec, camera_, options, &ids_).has_value());
  EXPECT_EQ(ids_.NewMapId(), 0);  // Nothing drawn.

  options.min_points = 100;
  IdSource ids(/*first_point_id=*/1000, /*first_map_id=*/7);
  const std::optional<Map> map = BuildInitialMap(rec, camera_, options, &ids);
  ASSERT_TRUE(map.has_value());
  EXPECT_EQ(map->id(), 7);
  EXPECT_GE(map->NumPoints(), rec.matches.size() * 9 / 10);
  EXPECT_TRUE(map->HasPoint(1000));
  // Scaled: the true baseline 0.3 over a true median depth of about 8.
  const double baseline = map->keyframe(1).Center().norm();
  EXPECT_GT(baseline, 0.02);
  EXPECT_LT(baseline, 0.08);
}

}  // namespace
}  // namespace slamdb
