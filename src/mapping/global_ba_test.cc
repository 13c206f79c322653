#include "mapping/global_ba.h"

#include <algorithm>
#include <map>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "mapping/mapping_test_util.h"
#include "util/background_task.h"

namespace slamdb {
namespace {

class GlobalBaTest : public ::testing::Test {
 protected:
  void SetUp() override {
    world_ = test::MakeWorld();
    context_ = MappingContext::Create(world_.camera, world_.scale_factors);
    for (int i = 0; i < 6; ++i) {
      kfs_.push_back(test::MakeKeyframe(world_, i, test::PathPose(i)));
    }
    std::vector<const test::SyntheticKeyframe*> ptrs;
    for (const auto& kf : kfs_) ptrs.push_back(&kf);
    const std::vector<int> labels = test::LabelsSeenAtLeast(kfs_, 3);
    labels_.insert(labels.begin(), labels.end());
    map_ = std::make_unique<Map>(test::MakeMapWithPoints(0, ptrs, world_, labels, &ids_));
  }

  // The map as a job started before keyframe `newest` was made would see it.
  GlobalBaJob JobWithout(frame_t newest) const {
    Map before = *map_;
    before.EraseKeyframe(newest);
    return MakeGlobalBaJob(before, /*gauge=*/0);
  }

  // Moves every keyframe and point by `world_move`
  // (x -> world_move * x): a BA result that moved the whole map rigidly.
  static BundleAdjustmentResult MovedRigidly(const GlobalBaJob& job, const Rigid3d& world_move) {
    BundleAdjustmentResult r;
    r.success = true;
    for (const auto& [id, pose] : job.problem.poses) r.poses[id] = pose * world_move.Inverse();
    for (const auto& [id, x] : job.problem.points) r.points[id] = world_move * x;
    return r;
  }

  // A point of the world that keyframe `kf` sees and the map lacks, added
  // with that one observation (as if triangulated after the job started).
  point3d_t AddPointSeenBy(frame_t kf, MapEditor* editor) {
    const test::SyntheticKeyframe& s = kfs_[kf];
    for (size_t i = 0; i < s.truth.size(); ++i) {
      if (s.truth[i] < 0 || labels_.count(s.truth[i])) continue;
      MapPoint p;
      p.id = ids_.NewPointId();
      p.position = world_.points[s.truth[i]];
      p.first_keyframe = kf;
      editor->AddPoint(p);
      editor->AddObservation(p.id, kf, static_cast<int32_t>(i));
      return p.id;
    }
    ADD_FAILURE() << "keyframe " << kf << " sees no point the map lacks";
    return kInvalidPoint3dId;
  }

  static void ExpectNear(const Rigid3d& a, const Rigid3d& b, const char* what) {
    EXPECT_LT((a.translation - b.translation).norm(), 1e-9) << what;
    EXPECT_LT(a.rotation.angularDistance(b.rotation), 1e-9) << what;
  }

  test::SyntheticWorld world_;
  MappingContext context_;
  std::vector<test::SyntheticKeyframe> kfs_;
  std::set<int> labels_;
  IdSource ids_;
  std::unique_ptr<Map> map_;
};

// A job's values are applied as adjusted; a keyframe and a point made while
// it ran follow their parents (here, with the whole map moved rigidly, by
// the same move); what was erased since is skipped.
TEST_F(GlobalBaTest, WhatWasMadeSinceFollowsAndWhatWasErasedIsSkipped) {
  GlobalBaOutcome outcome;
  outcome.job = JobWithout(5);
  ASSERT_EQ(outcome.job.problem.poses.size(), 5u);
  ASSERT_EQ(outcome.job.problem.fixed_pose_ids.size(), 1u);
  ASSERT_EQ(outcome.job.problem.fixed_pose_ids.count(0), 1u);  // The gauge.
  const Rigid3d move(Eigen::Quaterniond(Eigen::AngleAxisd(0.03, Eigen::Vector3d(1, 2, 3).normalized())),
                     Eigen::Vector3d(0.1, -0.05, 0.2));
  outcome.result = MovedRigidly(outcome.job, move);

  MapEditor editor(map_.get(), world_.scale_factors);
  const point3d_t made_since = AddPointSeenBy(5, &editor);
  const Eigen::Vector3d made_since_at = map_->point(made_since).position;
  // Observations of keyframe 1 (one flagged an outlier) and of keyframe 2,
  // which is culled before the result comes back.
  size_t outlier_of_1 = 0, outlier_of_2 = 0;
  for (size_t k = 0; k < outcome.job.problem.observations.size(); ++k) {
    const BundleAdjustmentObservation& o = outcome.job.problem.observations[k];
    if (o.pose_id == 1 && map_->point(o.point_id).observations.size() > 3) outlier_of_1 = k;
    if (o.pose_id == 2) outlier_of_2 = k;
  }
  ASSERT_EQ(outcome.job.problem.observations[outlier_of_1].pose_id, 1);
  ASSERT_EQ(outcome.job.problem.observations[outlier_of_2].pose_id, 2);
  outcome.result.outlier_observations = {std::min(outlier_of_1, outlier_of_2),
                                         std::max(outlier_of_1, outlier_of_2)};
  const BundleAdjustmentObservation outlier = outcome.job.problem.observations[outlier_of_1];
  editor.EraseKeyframe(2, 2);
  std::map<frame_t, Rigid3d> before;
  for (frame_t id : map_->KeyframeIds()) before[id] = map_->keyframe(id).cam_from_world;
  std::map<point3d_t, Eigen::Vector3d> points_before;
  for (const auto& [pid, p] : map_->points()) points_before[pid] = p.position;

  editor.BeginCorrection();
  const LocalBundleAdjustmentSummary s = ApplyGlobalBa(outcome, context_, 2, &editor);
  ASSERT_TRUE(s.ran) << s.skipped_reason;
  EXPECT_EQ(s.num_free_keyframes, 4);
  EXPECT_EQ(s.num_outliers, 1);  // Keyframe 2's is gone with it.
  EXPECT_EQ(map_->point(outlier.point_id).observations.count(1), 0u);

  EXPECT_FALSE(map_->HasKeyframe(2));
  ExpectNear(map_->keyframe(0).cam_from_world, before[0], "the gauge stays");
  for (frame_t id : {1, 3, 4}) {
    ExpectNear(map_->keyframe(id).cam_from_world, outcome.result.poses.at(id), "as adjusted");
  }
  ExpectNear(map_->keyframe(5).cam_from_world, before[5] * move.Inverse(), "made since");
  for (const auto& [pid, x] : points_before) {
    if (!map_->HasPoint(pid)) continue;
    EXPECT_LT((map_->point(pid).position - move * x).norm(), 1e-9) << pid;
  }
  EXPECT_LT((map_->point(made_since).position - move * made_since_at).norm(), 1e-9);

  // A correction: the frames of every moved keyframe follow.
  const MapDelta delta = editor.Finish();
  std::set<frame_t> corrected;
  for (const auto& [id, pose] : delta.corrected_keyframes) corrected.insert(id);
  EXPECT_EQ(corrected, (std::set<frame_t>{1, 3, 4, 5}));
}

// Keyframes made since whose ids run down from the job (as the recovery
// worker's, registered walking back): each follows the neighbour it shares
// most points with once that one has a new pose, whatever the id order.
TEST_F(GlobalBaTest, AChainOfNewKeyframesFollowsFromItsEndAtTheJob) {
  // The job: keyframes 3-5 (gauge 5); 0-2 made since, 2 next to the job.
  Map before = *map_;
  for (frame_t id : {0, 1, 2}) before.EraseKeyframe(id);
  GlobalBaOutcome outcome;
  outcome.job = MakeGlobalBaJob(before, /*gauge=*/5);
  ASSERT_EQ(outcome.job.problem.poses.size(), 3u);
  // Not rigid: keyframes 3 and 4 move apart, so the parent chosen shows.
  outcome.result.success = true;
  outcome.result.poses = outcome.job.problem.poses;
  outcome.result.points = outcome.job.problem.points;
  const Rigid3d move3(Eigen::Quaterniond(Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitY())),
                      Eigen::Vector3d(0.05, 0, 0));
  const Rigid3d move4(Eigen::Quaterniond(Eigen::AngleAxisd(-0.02, Eigen::Vector3d::UnitX())),
                      Eigen::Vector3d(0, 0.05, 0));
  outcome.result.poses.at(3) = outcome.result.poses.at(3) * move3.Inverse();
  outcome.result.poses.at(4) = outcome.result.poses.at(4) * move4.Inverse();

  // Covisibility edges only between neighbours: the weight above what
  // keyframe 0 shares with any keyframe of the job.
  const auto shared = [&](frame_t a, frame_t b) {
    int n = 0;
    for (const auto& [pid, p] : map_->points()) n += p.observations.count(a) && p.observations.count(b);
    return n;
  };
  MappingContext context = context_;
  context.min_covisibility_weight = std::max({shared(0, 3), shared(0, 4), shared(0, 5)}) + 1;
  ASSERT_GE(shared(0, 1), context.min_covisibility_weight);
  ASSERT_GE(shared(1, 2), context.min_covisibility_weight);
  ASSERT_GE(shared(2, 3), context.min_covisibility_weight);

  // Who follows whom: the most covisible among those posed a round before.
  const auto most_shared = [&](frame_t id, const std::set<frame_t>& posed) {
    for (frame_t n : CovisibleKeyframes(*map_, id, 0, context)) {
      if (posed.count(n)) return n;
    }
    return kInvalidFrameId;
  };
  std::map<frame_t, Rigid3d> expected = {{3, outcome.result.poses.at(3)},
                                         {4, outcome.result.poses.at(4)},
                                         {5, outcome.result.poses.at(5)}};
  std::set<frame_t> posed = {3, 4, 5}, waiting = {0, 1, 2};
  int rounds = 0;
  while (!waiting.empty()) {
    std::map<frame_t, Rigid3d> round;
    for (frame_t id : waiting) {
      const frame_t parent = most_shared(id, posed);
      if (parent == kInvalidFrameId) continue;
      round[id] = map_->keyframe(id).cam_from_world *
                  map_->keyframe(parent).cam_from_world.Inverse() * expected.at(parent);
    }
    ASSERT_FALSE(round.empty());
    for (const auto& [id, pose] : round) {
      expected[id] = pose;
      posed.insert(id);
      waiting.erase(id);
    }
    ++rounds;
  }
  // The premise: keyframe 0 waits for 1 or 2 (it shares too little with
  // the job), so one pass in id order would not do.
  EXPECT_GE(rounds, 2);

  MapEditor editor(map_.get(), world_.scale_factors);
  ASSERT_TRUE(ApplyGlobalBa(outcome, context, 2, &editor).ran);
  for (frame_t id : {0, 1, 2}) {
    ExpectNear(map_->keyframe(id).cam_from_world, expected.at(id), "followed");
  }
}

TEST_F(GlobalBaTest, AStoppedOrFailedAdjustmentChangesNothing) {
  GlobalBaOutcome outcome;
  outcome.job = MakeGlobalBaJob(*map_, 0);
  outcome.result = MovedRigidly(outcome.job, Rigid3d(Eigen::Quaterniond::Identity(),
                                                     Eigen::Vector3d(1, 0, 0)));
  const Map before = *map_;
  // Stopped (by a newer job) after some iterations, or failed.
  for (bool stopped : {true, false}) {
    outcome.result.stopped = stopped;
    outcome.result.success = stopped;
    MapEditor editor(map_.get(), world_.scale_factors);
    const LocalBundleAdjustmentSummary s = ApplyGlobalBa(outcome, context_, 2, &editor);
    EXPECT_FALSE(s.ran);
    EXPECT_FALSE(s.skipped_reason.empty());
    EXPECT_TRUE(editor.Finish().empty());
  }
  for (frame_t id : map_->KeyframeIds()) {
    ExpectNear(map_->keyframe(id).cam_from_world, before.keyframe(id).cam_from_world, "kept");
  }
}

// Run in a thread of its own (as LocalMapper does), the job gives exactly
// what the inline global BA gives.
TEST_F(GlobalBaTest, InItsOwnThreadItGivesWhatTheInlineAdjustmentGives) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  for (frame_t id : {1, 2, 3, 4, 5}) {
    map_->keyframe(id).cam_from_world.translation += 0.03 * Eigen::Vector3d(g(rng), g(rng), g(rng));
  }
  std::vector<point3d_t> point_ids;
  for (const auto& [pid, p] : map_->points()) point_ids.push_back(pid);
  std::sort(point_ids.begin(), point_ids.end());
  for (point3d_t pid : point_ids) {
    map_->point(pid).position += 0.05 * Eigen::Vector3d(g(rng), g(rng), g(rng));
  }
  BundleAdjustmentOptions options;
  options.max_iterations = 10;

  BackgroundTask<GlobalBaOutcome> task;
  task.Start([job = MakeGlobalBaJob(*map_, 0), context = context_, options](
                 const std::atomic<bool>& stop) { return RunGlobalBaJob(job, context, options, stop); });
  const std::optional<GlobalBaOutcome> outcome = task.Take(/*wait=*/true);
  ASSERT_TRUE(outcome.has_value());
  ASSERT_TRUE(outcome->result.success);
  EXPECT_FALSE(outcome->result.stopped);

  Map inline_map = *map_;
  MapEditor inline_editor(&inline_map, world_.scale_factors);
  ASSERT_TRUE(GlobalBundleAdjust(0, context_, options, 2, &inline_editor).ran);
  MapEditor editor(map_.get(), world_.scale_factors);
  ASSERT_TRUE(ApplyGlobalBa(*outcome, context_, 2, &editor).ran);
  for (frame_t id : map_->KeyframeIds()) {
    ExpectNear(map_->keyframe(id).cam_from_world, inline_map.keyframe(id).cam_from_world, "pose");
  }
  ASSERT_EQ(map_->NumPoints(), inline_map.NumPoints());
  for (const auto& [pid, p] : map_->points()) {
    EXPECT_LT((p.position - inline_map.point(pid).position).norm(), 1e-12) << pid;
  }
}

// A stop asked for ends the adjustment early, and the result says so (the
// map owner then drops it).
TEST_F(GlobalBaTest, AStoppedJobSaysSo) {
  const std::atomic<bool> stop{true};
  const GlobalBaOutcome outcome =
      RunGlobalBaJob(MakeGlobalBaJob(*map_, 0), context_, BundleAdjustmentOptions(), stop);
  EXPECT_TRUE(outcome.result.stopped);
  MapEditor editor(map_.get(), world_.scale_factors);
  EXPECT_FALSE(ApplyGlobalBa(outcome, context_, 2, &editor).ran);
}

}  // namespace
}  // namespace slamdb
