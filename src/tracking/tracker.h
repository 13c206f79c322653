// The forward tracker: monocular initialization, frame-to-frame tracking
// (constant-velocity motion model, reference keyframe fallback, local map),
// motion-only pose optimization, keyframe decision, relocalization and
// re-initialization (a new map, as ORB-SLAM3's Atlas).
//
// The tracker never changes a map: it reads the snapshot of the active map
// it is given and returns proposals (an initial map, a keyframe, point
// statistics) for the map owner. For every frame it returns the frame's
// ledger entry (FrameRecord) whatever happened, plus the events it caused.
//
// Modes (ORB-SLAM3 monocular, see initializer.h, frame_tracking.h,
// local_map.h, relocalizer.h, keyframe_decision.h for each step):
//  - initializing: frames are matched to a reference frame until the
//    two-view initializer succeeds (event init, or reinit for a later map;
//    a row update makes the reference a keyframe). Failures are lost with
//    not_initialized, too_few_features, too_few_matches or no_parallax and
//    carry their matches to the reference ("reference" frame matches).
//  - tracking: motion model (or reference keyframe), then the local map;
//    tracked frames carry their inlier 2D-3D matches, "keyframe" frame
//    matches to the reference keyframe, a PointStatsProposal, and sometimes
//    a KeyframeProposal. When a stage falls short, the local map is
//    searched around the predicted pose (predicted_pose_radius_factor);
//    frames tracked that way may have fewer inliers, become keyframes more
//    readily, and the frames after them are relocalized too, to re-anchor a
//    drifted pose (event relocalization). A failure is lost (tracking_failed
//    or too_few_matches; event lost) and starts relocalization, or a new
//    initialization when the map has fewer than min_keyframes_to_keep_map
//    keyframes.
//  - lost: relocalization every frame, in the lost map, then in the other
//    maps of the atlas (relocalization_failed until it works: event
//    relocalization); after reinit_after_frames failures, a new
//    initialization (MapReason::kReinit), during which the lost map is still
//    tried first (relocalize_while_initializing).
// Unreadable frames (no features) are lost with unreadable_image and change
// nothing; the motion model spans the gap.
//
// Snapshots may lag (threaded mode): until the owner's snapshot shows the
// new map the tracker uses the initial map it proposed, and a keyframe it
// proposed stays the reference keyframe until the snapshot has it.
//
// Thread safety: none; one thread calls Track() frame after frame.
// Deterministic for a fixed sequence of inputs and options (fixed seeds),
// snapshots included.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "geometry/camera.h"
#include "scene/frame_record.h"
#include "scene/map_point.h"
#include "scene/map_proposal.h"
#include "tracking/frame_tracking.h"
#include "tracking/initializer.h"
#include "tracking/keyframe_decision.h"
#include "tracking/local_map.h"
#include "tracking/relocalizer.h"

namespace slamdb {

struct TrackerOptions {
  // Monocular initialization (reference frame, matching, two-view, BA).
  InitializerOptions initializer;
  // Frame-to-frame tracking: motion model first, reference keyframe as the
  // fallback (and first when there is no velocity).
  MotionModelOptions motion_model;
  ReferenceKeyframeOptions reference_keyframe;
  // Local map tracking; the search radius factor is 1, or
  // relocalized_radius_factor on the first frame after a relocalization.
  LocalMapOptions local_map;
  double relocalized_radius_factor = 3.0;
  // When the frame-to-frame stages or local-map tracking fall short, the
  // local map is searched once more around the predicted (constant-velocity)
  // pose, with this radius factor, then with 1 around the refined pose,
  // before the frame is lost (0: off). A textured object over a third of a
  // KITTI view leaves the map 15-30 inliers for 10-20 frames: too few for
  // min_inliers, and for the motion model, which only projects the last
  // frame's points.
  double predicted_pose_radius_factor = 3.0;
  // A frame tracked that way needs this many inliers (min_inliers_after_
  // relocalization shortly after one); one with fewer than min_inliers is a
  // keyframe whenever one may be made (the reference-ratio test is waived).
  int min_inliers_from_prediction = 15;
  // ... and at least this share of the local-map points predicted in view
  // (0: no such test). A true pose finds a share of them even past an
  // occluder (KITTI with a textured object over a third of the view:
  // 15-19%); a wrong one only chance matches: the synthetic room after a
  // jump to an unseen side (tests/map_merge_test.cc) gave 18-21 inliers of
  // 990-1,110 (2%), tracked as if nothing had happened until it was lost.
  double predicted_pose_min_visible_share = 0.05;
  // The search is only tried on a frame with at least this share of
  // expected_keypoints (the extractor's budget; 0: any frame). A degraded
  // image gives fewer keypoints, and poses tracked on them drift: on
  // vamr_desk blurred (sigma 12 px, a third of the keypoints) the search
  // made the ATE 8% worse than losing those frames and recovering them. An
  // occluder leaves the count as it was.
  double predicted_pose_min_keypoint_share = 0.8;
  int expected_keypoints = 0;
  // A frame is tracked with at least min_inliers local-map inliers, or
  // min_inliers_after_relocalization within recent_relocalization_s seconds
  // of a relocalization (ORB-SLAM: 30 and 50 within a second).
  int min_inliers = 30;
  int min_inliers_after_relocalization = 50;
  double recent_relocalization_s = 1.0;
  // Motion-only pose optimization (scale_factor is taken from the pyramid).
  PoseOptimizationOptions pose_optimization;
  // max_frames should be the frame rate.
  KeyframeDecisionOptions keyframes;
  RelocalizerOptions relocalization;
  // A map with fewer keyframes than this when tracking fails is given up:
  // a new initialization starts at once (ORB-SLAM resets such a map).
  int min_keyframes_to_keep_map = 5;
  // After this many consecutive failed relocalizations a new map is
  // initialized (MapReason::kReinit); 0 never gives up on the lost map.
  // With 1 and relocalize_while_initializing, relocalization (in every map)
  // and the new initialization run side by side from the first failure:
  // the first to succeed wins (ORB-SLAM3 waits 3 s, then starts a new map
  // and relies on merging).
  int reinit_after_frames = 1;
  // While that new map is not yet initialized, every frame is first
  // relocalized in the lost map, and tracking goes on there when it works:
  // a camera that comes back to the mapped scene after a long blackout
  // (vamr_desk after 1.5 s of darkness or of a covered lens) returns to its
  // map instead of starting a second one. (ORB-SLAM3 starts the new map at
  // once and merges the two when place recognition finds the overlap.)
  bool relocalize_while_initializing = true;
  // The first map is not initialized before the tracker's frame number
  // `initialize_from_frame` (counted from 0 over the frames this tracker is
  // given, so a resumed run without a map counts from where it resumed);
  // earlier frames are lost with reason not_initialized. For benchmarks of the recovery worker: a late
  // initialization, such as ORB-SLAM3's at frame 142 of vamr_desk, on
  // frames whose content is not degraded. 0: from the first frame.
  int initialize_from_frame = 0;
  // Tracked non-keyframes name their reference keyframe
  // (FrameRecord::reference_keyframe_id), and app makes their final poses
  // follow it, and a culled keyframe's follow its nearest survivor, through
  // every later bundle adjustment (ORB-SLAM3's trajectory output). Off:
  // they keep their tracking-time poses. Off by default, measured: on
  // vamr_desk frames 0-389 (where the ground truth holds) ATE 3.0 mm off,
  // 7.3-8.6 mm on, because local BA of the later frames, where the board is
  // moved by hand, deforms the early keyframes; kitti00_200 unchanged
  // (1.052 m either way).
  bool frames_follow_keyframes = false;
  // Without frames_follow_keyframes: the same links, but frames follow only
  // corrections of their keyframes (a loop's pose graph, the global BA
  // after it; app's FramePoseLinks), not local BA. Measured on the 1,500-
  // frame synthetic loop (docs/place_recognition.md): ATE of the tracked
  // frames 0.88 cm on, 2.33 cm off (0.82 cm following every move); on
  // vamr_desk (no loop) nothing changes.
  bool frames_follow_corrections = true;

  bool Check() const;
};

// Where the tracker's time on one frame went (wall ms; 0 for a stage that
// did not run). Feature extraction is the caller's (Frame::extract_ms).
struct TrackTimings {
  double initialize_ms = 0;   // Matching to the reference, two-view, BA.
  double frame_ms = 0;        // Motion model / reference keyframe stage.
  double local_map_ms = 0;    // Building the local map (covisible points).
  double search_ms = 0;       // Projecting and matching local map points.
  double pose_ms = 0;         // Final motion-only pose optimization.
  double relocalize_ms = 0;   // Candidates, PnP RANSAC, local map.
  double keyframe_ms = 0;     // Statistics and the keyframe decision.
};

struct TrackOutput {
  FrameRecord record;                  // Always filled (tracked or not).
  TrackTimings timings;
  std::vector<MapProposal> proposals;  // For the map owner, in order.
  std::vector<EventRecord> events;     // init, reinit, relocalization, lost.
  // The frame would have become a keyframe had local mapping been idle: the
  // owner should ask local mapping to stop its bundle adjustment (ORB-SLAM's
  // InterruptBA), so the next frame can be one.
  bool keyframe_deferred = false;
  // Frames whose ledger rows change because of this frame: on
  // initialization, the reference frame becomes a tracked keyframe with a
  // pose (frame id, map, pose).
  struct RowUpdate {
    frame_t frame_id = kInvalidFrameId;
    map_t map_id = kInvalidMapId;
    Rigid3d cam_from_world;
    bool is_keyframe = false;
  };
  std::vector<RowUpdate> row_updates;
};

class Tracker {
 public:
  // `camera` gives K (keypoints are already undistorted); `ids` must outlive
  // the tracker.
  Tracker(const TrackerOptions& options, const Camera& camera,
          const std::vector<double>& scale_factors, IdSource* ids);
  ~Tracker();

  // Tracks one frame against `active_map` (null before the first map
  // exists; a snapshot of another map than the tracker's is ignored).
  // `mapping_idle` tells the keyframe decision whether local mapping can take
  // a keyframe now (ORB-SLAM's AcceptKeyFrames; in sequential mode true
  // makes a keyframe of every frame that passes the tracked-points test).
  // Frame ids must increase from call to call.
  TrackOutput Track(const Frame& frame, const MapSnapshot& active_map,
                    bool mapping_idle);
  // The same with the other maps of the atlas (the map owner's
  // Snapshots().others): a lost frame that no relocalization in the tracker's
  // map places is relocalized in each of them, and tracking goes on in the
  // first that works (event relocalization naming it; its proposals then
  // make it the active map).
  TrackOutput Track(const Frame& frame, const MapSnapshot& active_map,
                    const std::vector<MapSnapshot>& other_maps, bool mapping_idle);

  // A resumed run: `map` (rebuilt from the database, with keyframes) is the
  // active map and the tracker is lost in it, so the next frame relocalizes;
  // frames after `last_frame_id` follow. Before the first Track() only.
  void ResumeLost(const MapSnapshot& map, frame_t last_frame_id);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace slamdb
