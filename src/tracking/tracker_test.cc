#include "tracking/tracker.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "geometry/align.h"
#include "tracking/tracking_test_util.h"
#include "util/check.h"

namespace slamdb {
namespace {

constexpr double kDt = 1.0 / 30;

// A smooth hand-held-like path: sideways and forward drift with wobble,
// panning to the right (0.4 degrees a frame) so that the view changes.
Rigid3d PathPose(double t) {
  return test::LookingForward(
      {0.02 * t, 0.05 * std::sin(t / 10), 0.01 * t + 0.03 * std::sin(t / 7)},
      0.4 * t + 3.0 * std::sin(t / 20), 1.0 * std::sin(t / 15));
}

Eigen::Vector3d CenterOf(const Rigid3d& cam_from_world) {
  return cam_from_world.Inverse().translation;
}

class TrackerTest : public ::testing::Test {
 protected:
  TrackerTest() : world_(test::MakeWorld(2500)) {
    owner_.EnableMapping(&point_of_keypoint_, &ids_);
  }

  test::SyntheticFrame Render(frame_t id, const Rigid3d& pose,
                              double pixel_sigma = 0.5) {
    test::RenderOptions options;
    options.pixel_sigma = pixel_sigma;
    test::SyntheticFrame f = test::RenderFrame(world_, pose, id, id * kDt, options);
    truth_[id] = pose;
    point_of_keypoint_[id] = f.point_of_keypoint;
    return f;
  }
  // Frames [first, last) on the path, frame id = path time.
  std::vector<Frame> PathFrames(frame_t first, frame_t last) {
    std::vector<Frame> frames;
    for (frame_t id = first; id < last; ++id) {
      frames.push_back(Render(id, PathPose(static_cast<double>(id))).frame);
    }
    return frames;
  }

  // Frames [first, last) on the path that see only every 40th world point
  // (an occluder over most of the view: about 25 points); the rest of their
  // keypoints are random, as on a textured object.
  std::vector<Frame> OccludedFrames(frame_t first, frame_t last) {
    std::vector<Frame> frames;
    for (frame_t id = first; id < last; ++id) {
      test::SyntheticFrame f = Render(id, PathPose(static_cast<double>(id)));
      FrameFeatures kept;
      std::vector<int> points;
      std::mt19937_64 rng(static_cast<uint64_t>(id));
      for (size_t k = 0; k < f.point_of_keypoint.size(); ++k) {
        const int p = f.point_of_keypoint[k];
        const bool visible = p >= 0 && p % 40 == 0;
        Descriptor d = test::RandomDescriptor(&rng);
        if (visible) {
          std::copy_n(f.frame.features->DescriptorOf(static_cast<int>(k)),
                      kDescriptorBytes, d.begin());
        }
        test::AppendKeypoint(f.frame.features->keypoints[k], d, &kept);
        points.push_back(visible ? p : -1);
      }
      test::SyntheticFrame occluded = test::Finish(
          std::move(kept), std::move(points), id, id * kDt, &rng);
      point_of_keypoint_[id] = occluded.point_of_keypoint;
      frames.push_back(occluded.frame);
    }
    return frames;
  }

  // Frames 0-39 plain, 40-54 occluded (OccludedFrames), 55-69 plain.
  // The occluder hides 39 of 40 points: the frames keep 2.5% of the points
  // in view, under predicted_pose_min_visible_share unless `visible_share`
  // lowers it.
  std::vector<TrackOutput> RunOccluded(double predicted_pose_radius_factor,
                                       double visible_share = 0.0) {
    TrackerOptions options;
    options.predicted_pose_radius_factor = predicted_pose_radius_factor;
    options.predicted_pose_min_visible_share = visible_share;
    // ORB-SLAM's keyframe rules: the slow path's keyframes before the
    // occlusion then leave the occluded frames under min_inliers (the premise
    // below); with the baseline test fewer keyframes are made and more of
    // the occluded frames' points stay in reach.
    options.keyframes.min_baseline_depth_ratio = 0;
    auto tracker = MakeTracker(options);
    std::vector<TrackOutput> outputs =
        test::RunSequence(tracker.get(), &owner_, PathFrames(0, 40));
    for (const std::vector<Frame>& part :
         {OccludedFrames(40, 55), PathFrames(55, 70)}) {
      const std::vector<TrackOutput> more =
          test::RunSequence(tracker.get(), &owner_, part);
      outputs.insert(outputs.end(), more.begin(), more.end());
    }
    return outputs;
  }

  std::unique_ptr<Tracker> MakeTracker(const TrackerOptions& options = TrackerOptions()) {
    return std::make_unique<Tracker>(options, test::TestCamera(),
                                     test::TestScaleFactors(), &ids_);
  }

  // Sim(3) from the map of `map_id` to the world, over its tracked frames
  // (and the initialization reference from the row updates).
  std::optional<Sim3d> AlignMap(const std::vector<TrackOutput>& outputs,
                                map_t map_id, frame_t before = 1 << 30) {
    std::vector<Eigen::Vector3d> src, dst;
    for (const TrackOutput& out : outputs) {
      for (const TrackOutput::RowUpdate& row : out.row_updates) {
        if (row.map_id == map_id && row.frame_id < before) {
          src.push_back(CenterOf(row.cam_from_world));
          dst.push_back(CenterOf(truth_.at(row.frame_id)));
        }
      }
      const FrameRecord& r = out.record;
      if (r.status == FrameStatus::kTracked && r.map_id == map_id &&
          r.frame_id < before) {
        src.push_back(CenterOf(*r.cam_from_world));
        dst.push_back(CenterOf(truth_.at(r.frame_id)));
      }
    }
    return AlignPointSets(src, dst, AlignmentType::kSim3);
  }

  // Frames 0-29 on the path, ten garbage frames (five failed
  // relocalizations allowed, so a new map is being initialized), then frames
  // 40-69 back on the mapped path; the outputs of these last.
  std::vector<TrackOutput> LoseAndComeBack(bool relocalize_while_initializing) {
    TrackerOptions options;
    options.min_keyframes_to_keep_map = 0;
    options.reinit_after_frames = 5;
    options.relocalize_while_initializing = relocalize_while_initializing;
    auto tracker = MakeTracker(options);
    test::RunSequence(tracker.get(), &owner_, PathFrames(0, 30));
    std::vector<Frame> garbage;
    for (frame_t id = 30; id < 40; ++id) {
      garbage.push_back(test::GarbageFrame(id, id * kDt).frame);
    }
    test::RunSequence(tracker.get(), &owner_, garbage);
    return test::RunSequence(tracker.get(), &owner_, PathFrames(40, 70));
  }

  double PathLength(frame_t first, frame_t last) {
    double length = 0;
    for (frame_t id = first; id < last; ++id) {
      length += (CenterOf(PathPose(id + 1.0)) - CenterOf(PathPose(id))).norm();
    }
    return length;
  }

  test::SyntheticWorld world_;
  IdSource ids_;
  test::TestMapOwner owner_;
  std::map<frame_t, Rigid3d> truth_;
  std::map<frame_t, std::vector<int>> point_of_keypoint_;
};

int CountEvents(const std::vector<TrackOutput>& outputs, EventType type) {
  int n = 0;
  for (const TrackOutput& out : outputs) {
    for (const EventRecord& e : out.events) n += e.type == type;
  }
  return n;
}

frame_t FirstEventFrame(const std::vector<TrackOutput>& outputs, EventType type) {
  for (const TrackOutput& out : outputs) {
    for (const EventRecord& e : out.events) {
      if (e.type == type) return e.frame_id;
    }
  }
  return kInvalidFrameId;
}

TEST_F(TrackerTest, InitializesAndTracksASmoothTrajectory) {
  auto tracker = MakeTracker();
  const std::vector<TrackOutput> outputs =
      test::RunSequence(tracker.get(), &owner_, PathFrames(0, 80));
  const frame_t init = FirstEventFrame(outputs, EventType::kInit);
  ASSERT_NE(init, kInvalidFrameId);
  EXPECT_LE(init, 20);
  EXPECT_EQ(CountEvents(outputs, EventType::kInit), 1);
  EXPECT_EQ(CountEvents(outputs, EventType::kLost), 0);
  ASSERT_EQ(owner_.num_maps, 1);
  EXPECT_EQ(owner_.map_reasons[0], MapReason::kInit);

  // Before: lost, with the initializer's reasons and matches to the reference.
  EXPECT_EQ(outputs[0].record.reason, FailureReason::kNotInitialized);
  for (frame_t id = 1; id < init; ++id) {
    const FrameRecord& r = outputs[id].record;
    EXPECT_EQ(r.status, FrameStatus::kLost);
    EXPECT_EQ(r.reason, FailureReason::kNoParallax) << id;
    EXPECT_EQ(r.map_id, kInvalidMapId);
    ASSERT_EQ(r.frame_matches.size(), 1u);
    EXPECT_EQ(r.frame_matches[0].kind, "reference");
    EXPECT_GE(r.frame_matches[0].pairs.size(), 100u);
  }
  // The initialization: this frame a keyframe, the reference one too.
  const TrackOutput& init_out = outputs[init];
  ASSERT_EQ(init_out.row_updates.size(), 1u);
  EXPECT_TRUE(init_out.record.is_keyframe);
  EXPECT_TRUE(init_out.row_updates[0].is_keyframe);
  EXPECT_EQ(init_out.row_updates[0].frame_id,
            init_out.record.frame_matches[0].other_frame_id);

  // After: every frame tracked, with its matches.
  int keyframes = 0;
  for (frame_t id = init + 1; id < 80; ++id) {
    const FrameRecord& r = outputs[id].record;
    ASSERT_EQ(r.status, FrameStatus::kTracked) << "frame " << id;
    EXPECT_EQ(r.reason, FailureReason::kNone);
    EXPECT_EQ(r.map_id, 0);
    EXPECT_GE(r.num_matched_points, 30);
    EXPECT_EQ(r.num_matched_points, static_cast<int>(r.point_matches.size()));
    ASSERT_TRUE(r.rough_cam_from_world && r.cam_from_world);
    ASSERT_EQ(r.frame_matches.size(), 1u);
    EXPECT_EQ(r.frame_matches[0].kind, "keyframe");
    EXPECT_GT(r.frame_matches[0].pairs.size(), 20u);
    keyframes += r.is_keyframe;
  }
  // A keyframe now and then, not every frame.
  EXPECT_GE(keyframes, 2);
  EXPECT_LE(keyframes, 25);
  EXPECT_EQ(owner_.num_keyframes, keyframes);
  EXPECT_EQ(owner_.num_stats, 80 - init - 1);

  // Positions after the similarity alignment: error < 2% of the path.
  const std::optional<Sim3d> world_from_map = AlignMap(outputs, 0);
  ASSERT_TRUE(world_from_map.has_value());
  const double path = PathLength(init, 79);
  double max_error = 0;
  for (frame_t id = init; id < 80; ++id) {
    const Eigen::Vector3d c =
        *world_from_map * CenterOf(*outputs[id].record.cam_from_world);
    max_error = std::max(max_error, (c - CenterOf(truth_.at(id))).norm());
  }
  EXPECT_LT(max_error, 0.02 * path) << "path " << path << ", initialized at " << init
                                    << ", " << keyframes << " keyframes";
}

TEST_F(TrackerTest, StandbyNeverInitializes) {
  auto tracker = MakeTracker();
  std::vector<Frame> frames;
  for (frame_t id = 0; id < 40; ++id) {
    frames.push_back(Render(id, PathPose(0), /*pixel_sigma=*/0.3).frame);
  }
  const std::vector<TrackOutput> outputs =
      test::RunSequence(tracker.get(), &owner_, frames);
  for (frame_t id = 0; id < 40; ++id) {
    const TrackOutput& out = outputs[id];
    EXPECT_EQ(out.record.status, FrameStatus::kLost);
    EXPECT_EQ(out.record.reason, id == 0 ? FailureReason::kNotInitialized
                                         : FailureReason::kNoParallax);
    EXPECT_TRUE(out.events.empty());
    EXPECT_TRUE(out.proposals.empty());
  }
  EXPECT_EQ(owner_.num_maps, 0);
}

TEST_F(TrackerTest, PureRotationNeverInitializes) {
  auto tracker = MakeTracker();
  std::vector<Frame> frames;
  for (frame_t id = 0; id < 40; ++id) {
    frames.push_back(
        Render(id, test::LookingForward({0, 0, 0}, 0.6 * id, 0.2 * id)).frame);
  }
  const std::vector<TrackOutput> outputs =
      test::RunSequence(tracker.get(), &owner_, frames);
  int no_parallax = 0;
  for (const TrackOutput& out : outputs) {
    EXPECT_EQ(out.record.status, FrameStatus::kLost);
    no_parallax += out.record.reason == FailureReason::kNoParallax;
  }
  EXPECT_GE(no_parallax, 30);
  EXPECT_EQ(owner_.num_maps, 0);
}

TEST_F(TrackerTest, UnreadableFrameIsBridged) {
  auto tracker = MakeTracker();
  std::vector<Frame> frames = PathFrames(0, 50);
  frames[30] = test::UnreadableFrame(30, 30 * kDt);
  frames[31] = test::UnreadableFrame(31, 31 * kDt);
  const std::vector<TrackOutput> outputs =
      test::RunSequence(tracker.get(), &owner_, frames);
  ASSERT_NE(FirstEventFrame(outputs, EventType::kInit), kInvalidFrameId);
  ASSERT_LT(FirstEventFrame(outputs, EventType::kInit), 29);
  for (frame_t id : {30, 31}) {
    const FrameRecord& r = outputs[id].record;
    EXPECT_EQ(r.status, FrameStatus::kLost);
    EXPECT_EQ(r.reason, FailureReason::kUnreadableImage);
    EXPECT_TRUE(r.keypoints.empty());
    EXPECT_TRUE(outputs[id].proposals.empty());
  }
  EXPECT_EQ(CountEvents(outputs, EventType::kLost), 0);
  for (frame_t id = 32; id < 50; ++id) {
    EXPECT_EQ(outputs[id].record.status, FrameStatus::kTracked) << id;
  }
  // The prediction over the gap came from the velocity: much closer to the
  // result than the last pose.
  const FrameRecord& after = outputs[32].record;
  const double stale = (CenterOf(*outputs[29].record.cam_from_world) -
                        CenterOf(*after.cam_from_world)).norm();
  EXPECT_LT((CenterOf(*after.rough_cam_from_world) -
             CenterOf(*after.cam_from_world)).norm(), 0.5 * stale);
}

TEST_F(TrackerTest, OccludedFramesAreLostWithoutThePredictedPoseSearch) {
  // The premise of the next test: the occluded frames are too few for
  // local-map tracking (min_inliers = 30).
  const std::vector<TrackOutput> outputs = RunOccluded(/*radius_factor=*/0.0);
  EXPECT_GE(CountEvents(outputs, EventType::kLost), 1);
  EXPECT_EQ(outputs[45].record.status, FrameStatus::kLost);
}

TEST_F(TrackerTest, FewInliersAreTrackedFromThePredictedPose) {
  const std::vector<TrackOutput> outputs =
      RunOccluded(TrackerOptions().predicted_pose_radius_factor);
  EXPECT_EQ(CountEvents(outputs, EventType::kLost), 0);
  int weak_keyframes = 0;
  for (frame_t id = 40; id < 70; ++id) {
    const FrameRecord& r = outputs[id].record;
    ASSERT_EQ(r.status, FrameStatus::kTracked) << id;
    if (id < 55) {
      EXPECT_LT(r.num_matched_points, 30) << id;
      EXPECT_GE(r.num_matched_points, 15) << id;
      weak_keyframes += r.is_keyframe;
    }
  }
  // Weak frames are keyframes whenever one may be made (mapping is idle
  // here) and they track more than 15 points.
  EXPECT_GE(weak_keyframes, 5);
  // The poses through the occlusion: error < 2% of the path after the
  // similarity alignment, as for a plain path (InitializesAndTracks...).
  const std::optional<Sim3d> sim = AlignMap(outputs, outputs[69].record.map_id);
  ASSERT_TRUE(sim.has_value());
  const double path = PathLength(0, 69);
  for (frame_t id = 40; id < 55; ++id) {
    EXPECT_LT((*sim * CenterOf(*outputs[id].record.cam_from_world) -
               CenterOf(truth_.at(id))).norm(),
              0.02 * path)
        << id;
  }
}

TEST_F(TrackerTest, FromThePredictedPoseTooSmallAShareOfTheViewIsNotTracked) {
  // The same frames with the default share (5%): their 2.5% of the points in
  // view is what chance matches give after a jump to an unseen place.
  const TrackerOptions defaults;
  ASSERT_GT(defaults.predicted_pose_min_visible_share, 0.025);
  const std::vector<TrackOutput> outputs =
      RunOccluded(defaults.predicted_pose_radius_factor,
                  defaults.predicted_pose_min_visible_share);
  EXPECT_GE(CountEvents(outputs, EventType::kLost), 1);
  EXPECT_EQ(outputs[45].record.status, FrameStatus::kLost);
}

TEST_F(TrackerTest, LostOnGarbageAndRelocalizedOnAKnownView) {
  auto tracker = MakeTracker();
  std::vector<Frame> frames = PathFrames(0, 70);
    std::vector<TrackOutput> outputs = test::RunSequence(tracker.get(), &owner_, frames);
  ASSERT_EQ(outputs[69].record.status, FrameStatus::kTracked);
  ASSERT_GE(owner_.num_keyframes + 2, TrackerOptions().min_keyframes_to_keep_map);
  const std::optional<Sim3d> world_from_map = AlignMap(outputs, 0);
  ASSERT_TRUE(world_from_map.has_value());

  // Garbage: lost once, then failed relocalizations.
  std::vector<Frame> garbage;
  for (frame_t id = 70; id < 75; ++id) {
    garbage.push_back(test::GarbageFrame(id, id * kDt).frame);
  }
  const std::vector<TrackOutput> lost = test::RunSequence(tracker.get(), &owner_, garbage);
  EXPECT_EQ(lost[0].record.reason, FailureReason::kTooFewMatches);
  EXPECT_EQ(CountEvents(lost, EventType::kLost), 1);
  EXPECT_EQ(FirstEventFrame(lost, EventType::kLost), 70);
  // The first failed relocalization starts a new initialization too
  // (reinit_after_frames 1): later frames carry the initializer's reason,
  // and are still relocalized in the lost map first.
  EXPECT_EQ(lost[1].record.reason, FailureReason::kRelocalizationFailed);
  for (size_t i = 1; i < lost.size(); ++i) {
    EXPECT_EQ(lost[i].record.status, FrameStatus::kLost);
    EXPECT_NE(lost[i].record.reason, FailureReason::kNone);
    EXPECT_TRUE(lost[i].proposals.empty());
  }

  // Back at the view of frame 20: relocalized, then tracked on.
  std::vector<Frame> back;
  for (frame_t id = 75; id < 85; ++id) {
    back.push_back(Render(id, PathPose(20.0 + 0.5 * (id - 75))).frame);
  }
  const std::vector<TrackOutput> after = test::RunSequence(tracker.get(), &owner_, back);
  EXPECT_EQ(CountEvents(after, EventType::kRelocalization), 1);
  EXPECT_EQ(FirstEventFrame(after, EventType::kRelocalization), 75);
  const double path = PathLength(0, 69);
  for (const TrackOutput& out : after) {
    const FrameRecord& r = out.record;
    ASSERT_EQ(r.status, FrameStatus::kTracked) << r.frame_id;
    EXPECT_EQ(r.map_id, 0);
    const Eigen::Vector3d c = *world_from_map * CenterOf(*r.cam_from_world);
    EXPECT_LT((c - CenterOf(truth_.at(r.frame_id))).norm(), 0.02 * path) << r.frame_id;
  }
  EXPECT_GE(after[0].record.num_matched_points, 50);
}

TEST_F(TrackerTest, YoungMapIsGivenUpAndReinitialized) {
  TrackerOptions options;
  options.min_keyframes_to_keep_map = 1000;
  auto tracker = MakeTracker(options);
  std::vector<TrackOutput> outputs =
      test::RunSequence(tracker.get(), &owner_, PathFrames(0, 30));
  ASSERT_EQ(CountEvents(outputs, EventType::kInit), 1);
  const std::vector<TrackOutput> lost = test::RunSequence(
      tracker.get(), &owner_, {test::GarbageFrame(30, 30 * kDt).frame});
  EXPECT_EQ(CountEvents(lost, EventType::kLost), 1);
  // Initializing again (no relocalization attempts): a new map on its own.
  const std::vector<TrackOutput> again =
      test::RunSequence(tracker.get(), &owner_, PathFrames(31, 70));
  EXPECT_EQ(CountEvents(again, EventType::kRelocalization), 0);
  EXPECT_EQ(CountEvents(again, EventType::kReinit), 1);
  EXPECT_EQ(again[0].record.reason, FailureReason::kTooFewMatches);
  ASSERT_EQ(owner_.num_maps, 2);
  EXPECT_EQ(owner_.map_reasons[1], MapReason::kReinit);
  EXPECT_EQ(again.back().record.map_id, 1);
  EXPECT_EQ(again.back().record.status, FrameStatus::kTracked);
}

TEST_F(TrackerTest, ReinitializesAfterFailedRelocalizations) {
  TrackerOptions options;
  options.min_keyframes_to_keep_map = 0;
  options.reinit_after_frames = 5;
  auto tracker = MakeTracker(options);
  test::RunSequence(tracker.get(), &owner_, PathFrames(0, 30));
  std::vector<Frame> garbage;
  for (frame_t id = 30; id < 36; ++id) {
    garbage.push_back(test::GarbageFrame(id, id * kDt).frame);
  }
  const std::vector<TrackOutput> lost = test::RunSequence(tracker.get(), &owner_, garbage);
  EXPECT_EQ(CountEvents(lost, EventType::kLost), 1);
  for (size_t i = 1; i < lost.size(); ++i) {
    EXPECT_EQ(lost[i].record.reason, FailureReason::kRelocalizationFailed);
  }
  // A different scene: relocalization could not help, a new map starts.
  world_ = test::MakeWorld(2500, /*seed=*/2);
  const std::vector<TrackOutput> again =
      test::RunSequence(tracker.get(), &owner_, PathFrames(36, 70));
  EXPECT_EQ(CountEvents(again, EventType::kReinit), 1);
  ASSERT_EQ(owner_.num_maps, 2);
  EXPECT_EQ(owner_.map_reasons[1], MapReason::kReinit);
  EXPECT_EQ(again.back().record.map_id, 1);
  EXPECT_EQ(again.back().record.status, FrameStatus::kTracked);
}

TEST_F(TrackerTest, ReturnsToTheLostMapWhileInitializingANewOne) {
  // The first frame back relocalizes in the old map; no second map.
  const std::vector<TrackOutput> back = LoseAndComeBack(true);
  EXPECT_EQ(CountEvents(back, EventType::kReinit), 0);
  ASSERT_EQ(CountEvents(back, EventType::kRelocalization), 1);
  EXPECT_EQ(FirstEventFrame(back, EventType::kRelocalization), 40);
  EXPECT_EQ(owner_.num_maps, 1);
  for (const TrackOutput& out : back) {
    EXPECT_EQ(out.record.status, FrameStatus::kTracked) << out.record.frame_id;
    EXPECT_EQ(out.record.map_id, 0) << out.record.frame_id;
  }
}

TEST_F(TrackerTest, WithoutRelocalizingWhileInitializingTheSameFramesMakeANewMap) {
  const std::vector<TrackOutput> back = LoseAndComeBack(false);
  EXPECT_EQ(CountEvents(back, EventType::kRelocalization), 0);
  EXPECT_EQ(CountEvents(back, EventType::kReinit), 1);
  EXPECT_EQ(owner_.num_maps, 2);
  EXPECT_EQ(back.back().record.map_id, 1);
}

// Local mapping merges the active map into another one (scaled, turned,
// shifted): the tracker carries its poses over and goes on in that map.
TEST_F(TrackerTest, FollowsItsMapIntoTheMapItWasMergedInto) {
  auto tracker = MakeTracker();
  std::vector<TrackOutput> outputs =
      test::RunSequence(tracker.get(), &owner_, PathFrames(0, 40));
  ASSERT_EQ(outputs.back().record.map_id, 0);
  Sim3d into_from_old;
  into_from_old.scale = 2.5;
  into_from_old.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.8, Eigen::Vector3d(0.3, 1, 0).normalized()));
  into_from_old.translation = Eigen::Vector3d(1, -2, 3);
  owner_.MergeInto(5, into_from_old, 39);
  const std::vector<TrackOutput> after =
      test::RunSequence(tracker.get(), &owner_, PathFrames(40, 80));
  for (const TrackOutput& out : after) {
    ASSERT_EQ(out.record.status, FrameStatus::kTracked) << out.record.frame_id;
    EXPECT_EQ(out.record.map_id, 5);
    for (const EventRecord& e : out.events) EXPECT_NE(e.type, EventType::kLost);
  }
  // Both stretches align to the world, and the two maps' frames differ by
  // the merge's similarity: the scale did not jump.
  const std::optional<Sim3d> world_from_old = AlignMap(outputs, 0);
  const std::optional<Sim3d> world_from_into = AlignMap(after, 5);
  ASSERT_TRUE(world_from_old && world_from_into);
  EXPECT_NEAR(world_from_into->scale * into_from_old.scale / world_from_old->scale, 1.0, 0.03);
  const double path = PathLength(40, 79);
  double max_error = 0;
  for (const TrackOutput& out : after) {
    const Eigen::Vector3d c = *world_from_into * CenterOf(*out.record.cam_from_world);
    max_error = std::max(max_error, (c - CenterOf(truth_.at(out.record.frame_id))).norm());
  }
  EXPECT_LT(max_error, 0.02 * path);
  // The first frame after the merge continues the last one before it.
  const Eigen::Vector3d last_before = *world_from_old * CenterOf(*outputs.back().record.cam_from_world);
  const Eigen::Vector3d first_after = *world_from_into * CenterOf(*after.front().record.cam_from_world);
  EXPECT_LT((first_after - last_before).norm(),
            3 * (CenterOf(truth_.at(40)) - CenterOf(truth_.at(39))).norm() + 0.01 * path);
}

// Lost in its map, the tracker relocalizes in another map of the atlas: a
// first map of one place, a loss, a second map of a place 100 m away, then
// the camera is back at the first place, which the second map never saw.
TEST_F(TrackerTest, RelocalizesInAnotherMapOfTheAtlas) {
  const size_t n = world_.points.size();
  std::mt19937_64 rng(11);
  for (size_t i = 0; i < n; ++i) {  // The second place: same layout, new looks.
    world_.points.push_back(world_.points[i] + Eigen::Vector3d(100, 0, 0));
    world_.descriptors.push_back(test::RandomDescriptor(&rng));
    world_.angles_deg.push_back(world_.angles_deg[i]);
    world_.octave_distance.push_back(world_.octave_distance[i]);
  }
  const auto far_pose = [](double t) {
    Rigid3d p = PathPose(t);
    p.translation -= p.rotation * Eigen::Vector3d(100, 0, 0);
    return p;
  };
  TrackerOptions options;
  options.min_keyframes_to_keep_map = 0;
  options.reinit_after_frames = 5;
  auto tracker = MakeTracker(options);
  std::vector<TrackOutput> first = test::RunSequence(tracker.get(), &owner_, PathFrames(0, 30));
  const MapSnapshot first_map = owner_.Snapshot();
  ASSERT_EQ(first_map->id(), 0);
  std::vector<TrackOutput> outputs;
  const auto run = [&](frame_t id, const Rigid3d& pose) {
    outputs.push_back(tracker->Track(Render(id, pose).frame, owner_.Snapshot(), {first_map}, true));
    owner_.Apply(outputs.back());
  };
  for (frame_t id = 30; id < 40; ++id) {
    outputs.push_back(tracker->Track(test::GarbageFrame(id, id * kDt).frame, owner_.Snapshot(),
                                     {first_map}, true));
  }
  for (frame_t id = 40; id < 80; ++id) run(id, far_pose(static_cast<double>(id - 40)));
  ASSERT_EQ(owner_.Snapshot()->id(), 1) << "no second map at the far place";
  ASSERT_EQ(outputs.back().record.map_id, 1);
  for (frame_t id = 80; id < 100; ++id) run(id, PathPose(static_cast<double>(id - 70)));

  frame_t relocalized = kInvalidFrameId;
  for (const TrackOutput& out : outputs) {
    for (const EventRecord& e : out.events) {
      if (e.type == EventType::kRelocalization && e.map_id == 0 && relocalized == kInvalidFrameId) {
        relocalized = e.frame_id;
        EXPECT_NE(e.detail.find("lost in map 1"), std::string::npos) << e.detail;
      }
    }
  }
  ASSERT_NE(relocalized, kInvalidFrameId);
  EXPECT_LE(relocalized, 83);  // Within a few frames of coming back.
  // From then on tracked in the first map, where that map puts the camera.
  const std::optional<Sim3d> world_from_first = AlignMap(first, 0);
  ASSERT_TRUE(world_from_first.has_value());
  int tracked = 0;
  for (const TrackOutput& out : outputs) {
    const FrameRecord& r = out.record;
    if (r.frame_id < relocalized) continue;
    ASSERT_EQ(r.status, FrameStatus::kTracked) << r.frame_id;
    EXPECT_EQ(r.map_id, 0);
    const Eigen::Vector3d c = *world_from_first * CenterOf(*r.cam_from_world);
    EXPECT_LT((c - CenterOf(truth_.at(r.frame_id))).norm(), 0.05) << r.frame_id;
    ++tracked;
  }
  EXPECT_GE(tracked, 15);
}

TEST_F(TrackerTest, StaleSnapshotsAsInThreadedMode) {
  // The owner lags: the tracker sees the map as it was three frames ago
  // (null right after the initialization), as when local mapping runs in
  // its own thread.
  auto tracker = MakeTracker();
  const std::vector<Frame> frames = PathFrames(0, 80);
  std::vector<MapSnapshot> history;
  std::vector<TrackOutput> outputs;
  for (const Frame& frame : frames) {
    const MapSnapshot stale =
        history.size() >= 3 ? history[history.size() - 3] : nullptr;
    outputs.push_back(tracker->Track(frame, stale, /*mapping_idle=*/true));
    owner_.Apply(outputs.back());
    history.push_back(owner_.Snapshot());
  }
  const frame_t init = FirstEventFrame(outputs, EventType::kInit);
  ASSERT_NE(init, kInvalidFrameId);
  EXPECT_EQ(CountEvents(outputs, EventType::kLost), 0);
  for (frame_t id = init + 1; id < 80; ++id) {
    EXPECT_EQ(outputs[id].record.status, FrameStatus::kTracked) << id;
  }
  const std::optional<Sim3d> world_from_map = AlignMap(outputs, 0);
  ASSERT_TRUE(world_from_map.has_value());
  double max_error = 0;
  for (frame_t id = init; id < 80; ++id) {
    const Eigen::Vector3d c =
        *world_from_map * CenterOf(*outputs[id].record.cam_from_world);
    max_error = std::max(max_error, (c - CenterOf(truth_.at(id))).norm());
  }
  EXPECT_LT(max_error, 0.02 * PathLength(init, 79));
}

// Local mapping busy on every frame: a keyframe only when max_frames have
// passed; a frame that would have been one had mapping been idle says so
// (keyframe_deferred), so the owner can stop the local BA in the way. An
// idle mapper never gets that request.
TEST_F(TrackerTest, KeyframesDeferredWhileMappingIsBusyAreReported) {
  TrackerOptions options;
  options.keyframes.max_frames = 10;
  for (const bool idle : {true, false}) {
    IdSource ids;
    test::TestMapOwner owner;
    Tracker tracker(options, test::TestCamera(), test::TestScaleFactors(), &ids);
    int deferred = 0, keyframes = 0;
    frame_t last_keyframe = kInvalidFrameId;
    for (const Frame& frame : PathFrames(0, 80)) {
      const TrackOutput out = tracker.Track(frame, owner.Snapshot(), idle);
      owner.Apply(out);
      if (out.record.status != FrameStatus::kTracked) continue;
      EXPECT_FALSE(out.keyframe_deferred && out.record.is_keyframe) << frame.id;
      deferred += out.keyframe_deferred;
      if (out.record.is_keyframe) {
        if (!idle && last_keyframe != kInvalidFrameId && out.events.empty()) {
          EXPECT_GE(frame.id - last_keyframe, options.keyframes.max_frames) << frame.id;
        }
        last_keyframe = frame.id;
        ++keyframes;
      }
    }
    if (idle) {
      EXPECT_EQ(deferred, 0);
    } else {
      EXPECT_GT(deferred, 0);
    }
    EXPECT_GE(keyframes, 3) << idle;
  }
}

void ExpectSameRecord(const FrameRecord& a, const FrameRecord& b) {
  EXPECT_EQ(a.frame_id, b.frame_id);
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.reason, b.reason);
  EXPECT_EQ(a.map_id, b.map_id);
  EXPECT_EQ(a.is_keyframe, b.is_keyframe);
  EXPECT_EQ(a.num_matched_points, b.num_matched_points);
  ASSERT_EQ(a.cam_from_world.has_value(), b.cam_from_world.has_value());
  if (a.cam_from_world) {
    EXPECT_EQ(a.cam_from_world->translation, b.cam_from_world->translation);
    EXPECT_EQ(a.cam_from_world->rotation.coeffs(), b.cam_from_world->rotation.coeffs());
  }
  ASSERT_EQ(a.rough_cam_from_world.has_value(), b.rough_cam_from_world.has_value());
  if (a.rough_cam_from_world) {
    EXPECT_EQ(a.rough_cam_from_world->translation, b.rough_cam_from_world->translation);
  }
  ASSERT_EQ(a.point_matches.size(), b.point_matches.size());
  for (size_t i = 0; i < a.point_matches.size(); ++i) {
    EXPECT_EQ(a.point_matches[i].keypoint_idx, b.point_matches[i].keypoint_idx);
    EXPECT_EQ(a.point_matches[i].point_id, b.point_matches[i].point_id);
  }
  ASSERT_EQ(a.frame_matches.size(), b.frame_matches.size());
  for (size_t i = 0; i < a.frame_matches.size(); ++i) {
    EXPECT_EQ(a.frame_matches[i].other_frame_id, b.frame_matches[i].other_frame_id);
    EXPECT_EQ(a.frame_matches[i].pairs, b.frame_matches[i].pairs);
  }
}

TEST_F(TrackerTest, Deterministic) {
  std::vector<Frame> frames = PathFrames(0, 45);
  frames[25] = test::UnreadableFrame(25, 25 * kDt);
  frames[35] = test::GarbageFrame(35, 35 * kDt).frame;
  std::vector<std::vector<TrackOutput>> runs;
  for (int run = 0; run < 2; ++run) {
    IdSource ids;
    test::TestMapOwner owner;
    owner.EnableMapping(&point_of_keypoint_, &ids);
    Tracker tracker(TrackerOptions(), test::TestCamera(), test::TestScaleFactors(), &ids);
    runs.push_back(test::RunSequence(&tracker, &owner, frames));
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  for (size_t i = 0; i < runs[0].size(); ++i) {
    SCOPED_TRACE(i);
    ExpectSameRecord(runs[0][i].record, runs[1][i].record);
    EXPECT_EQ(runs[0][i].proposals.size(), runs[1][i].proposals.size());
    ASSERT_EQ(runs[0][i].events.size(), runs[1][i].events.size());
    for (size_t e = 0; e < runs[0][i].events.size(); ++e) {
      EXPECT_EQ(runs[0][i].events[e].type, runs[1][i].events[e].type);
      EXPECT_EQ(runs[0][i].events[e].detail, runs[1][i].events[e].detail);
    }
  }
}

TEST(TrackerOptionsTest, Check) {
  EXPECT_TRUE(TrackerOptions().Check());
  TrackerOptions bad;
  bad.min_inliers = -1;
  EXPECT_FALSE(bad.Check());
  bad = TrackerOptions();
  bad.local_map.visibility.min_view_cos = 2;
  EXPECT_FALSE(bad.Check());
  bad = TrackerOptions();
  bad.predicted_pose_min_visible_share = 1.5;
  EXPECT_FALSE(bad.Check());
  IdSource ids;
  EXPECT_THROW(
      { Tracker tracker(bad, test::TestCamera(), test::TestScaleFactors(), &ids); },
      CheckError);
  // Frame ids must increase.
  Tracker tracker(TrackerOptions(), test::TestCamera(), test::TestScaleFactors(), &ids);
  tracker.Track(test::UnreadableFrame(5, 0.5), nullptr, true);
  EXPECT_THROW(tracker.Track(test::UnreadableFrame(5, 0.5), nullptr, true), CheckError);
}

}  // namespace
}  // namespace slamdb
