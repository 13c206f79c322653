// The recovery worker (Dou et al., Sensors 2024): after the tracker
// initializes a map, re-initializes a new one or relocalizes, the untracked
// frames before that moment are read back from the database and registered
// in reverse order, each against the nearest frame already posed (the
// trigger frame first, then each frame recovered before it), by
// RegisterFrame on the stored keypoints and descriptors. No image is read
// and no feature extracted.
//
// Which frames: walking back from the trigger, every `lost` frame is tried;
// for an initialization the reference keyframe of the new map is passed
// (it becomes the neighbour); any other posed frame, the start of the
// sequence or max_consecutive_failures failures in a row end the walk.
// A frame that fails is reported unrecoverable with its reason and does not
// become a neighbour, so it disturbs none of the frames before it.
//
// Keyframes (step 4 of the method): a recovered frame that is novel (it
// sees less than keyframe_ref_ratio of its best keyframe's points) and at
// least keyframe_min_gap frames from every keyframe of the map is handed to
// the map owner as a keyframe from recovery, so local mapping triangulates
// its new points (origin recovery) and bundle-adjusts it; the frames before
// it are then registered against the map snapshot that holds it.
//
// New points (step 3) for the frames that are not made keyframes: when a
// frame cannot be registered against its neighbour's points, the
// neighbour's keypoints that matched no point are paired with those of a
// recovered frame up to three frames after it (for parallax) under the
// epipolar constraint and triangulated, with the map owner's own tests (a
// PairTriangulator, which app implements with mapping's functions), and
// the frame is tried again with these walk points too. So a walk goes on
// where the camera saw what the map never held (a car moving forward before
// a late initialization), and a frame that registers without them is
// registered as before. From the first time a walk needed them, every
// recovered frame of that walk gets its walk points at once. Walk points
// found in a frame serve the frames before it. They live for one walk and
// do not enter the map; points from recovery enter it through recovery
// keyframes (origin recovery). A recovered frame's written point matches
// name map points only; its matches with the neighbour include the walk
// points'.
//
// The worker changes nothing itself: it reads the database and the map
// snapshots, and hands every outcome to its sink (which writes it and owns
// the map changes).
//
// Thread safety: Recover() is const and may run in any one thread at a time
// with its own read-only Database connection.
#pragma once

#include <string>
#include <memory>
#include <vector>

#include "db/database.h"
#include "estimators/projection.h"
#include "recovery/frame_registration.h"
#include "scene/map.h"
#include "scene/map_proposal.h"

namespace slamdb {

struct RecoveryOptions {
  FrameRegistrationOptions registration;
  // The walk back ends after this many failed frames in a row.
  int max_consecutive_failures = 30;
  // Also try frames an earlier run marked unrecoverable (slamdb_recover).
  bool retry_unrecoverable = false;
  // Keyframes from recovered frames (see above). On vamr_desk's seven
  // recovery cases (tools/recovery_bench.sh, 2026-12-24) they lower the ATE
  // of frames 0-389 or leave it within 0.2 mm, and on the synthetic loop
  // they take the frames before the initialization from 12.7 to 0.8 cm
  // (docs/robustness.md). Off: forward tracking is bit-identical to
  // --no-recovery.
  bool insert_keyframes = true;
  double keyframe_ref_ratio = 0.9;
  int keyframe_min_gap = 5;
  // Nor does a degraded frame (blurred, dark: fewer keypoints than this
  // share of expected_keypoints, the extractor's budget; 0: any), whose
  // points would be poorly placed, or one that moved less than this share
  // of its points' median depth from its best keyframe (as tracking's
  // keyframes, tracking.keyframe_min_baseline_depth_ratio; 0: any): it
  // adds nothing local BA can triangulate.
  double keyframe_min_keypoint_share = 0.8;
  int expected_keypoints = 0;
  double keyframe_min_baseline_depth_ratio = 0.02;
  // Points of the best keyframe counted for the ratio: those with at least
  // this many observations (ORB-SLAM's nMinObs).
  int keyframe_min_observations = 2;
  // Walk points (see above), when the worker has a PairTriangulator.
  bool triangulate_points = true;

  bool Check() const;
};

// A recovered frame, as the keyframe decision sees it.
struct NovelFrameQuery {
  frame_t frame_id = kInvalidFrameId;
  size_t num_keypoints = 0;
  int num_inliers = 0;
  frame_t best_keyframe = kInvalidFrameId;  // Of the registration.
  Rigid3d cam_from_world;
  std::vector<point3d_t> point_ids;  // Its inlier map points.
};

// Whether the recovered frame is a keyframe the map lacks (options'
// keyframe_* fields; insert_keyframes is the caller's).
bool IsNovelRecoveredFrame(const RecoveryOptions& options, const Map& map,
                           const NovelFrameQuery& frame);

struct RecoveryTrigger {
  EventType cause = EventType::kInit;  // kInit, kReinit or kRelocalization.
  frame_t frame_id = kInvalidFrameId;  // Posed in map_id.
  map_t map_id = kInvalidMapId;
  // For an initialization: the new map's other initial keyframe.
  frame_t reference_frame_id = kInvalidFrameId;
};

// The outcome for one untracked frame.
struct FrameRecovery {
  frame_t frame_id = kInvalidFrameId;
  bool recovered = false;
  Rigid3d cam_from_world;  // When recovered.
  FailureReason reason = FailureReason::kNone;  // When not.
  double recover_ms = 0;  // All of it, reading the row included ...
  double read_ms = 0;     // ... which took this long.
  // RegisterFrame's step times (see FrameRegistrationResult), summed over
  // both attempts when the frame was tried again with walk points.
  double neighbor_search_ms = 0, pnp_ms = 0, pnp_refine_ms = 0,
         local_search_ms = 0, final_refine_ms = 0;
  bool is_keyframe = false;  // Handed to the map owner as a keyframe.
  int num_walk_points = 0;     // Triangulated with the neighbour ...
  double triangulate_ms = 0;   // ... in this long (part of recover_ms).
  std::vector<PointMatch> point_matches;  // Inliers, when recovered.
  FrameMatches neighbor_matches;          // kind "recovery".
  frame_t best_keyframe = kInvalidFrameId;
};

struct RecoveryReport {
  RecoveryTrigger trigger;
  std::vector<FrameRecovery> frames;  // In processing order (ids descending).
  int num_recovered = 0;
  int num_failed = 0;
  int num_keyframes = 0;
  int num_walk_points = 0;
  bool stopped_after_failures = false;
  double total_ms = 0;

  // One line for the recovery_end event.
  std::string Summary() const;
};

// A keypoint pair of two posed views and its triangulated world point.
struct TriangulatedPair {
  int32_t idx1 = -1;
  int32_t idx2 = -1;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

// Where the pairs of two views close in time can be (0: no bound).
struct PairBounds {
  double max_disparity_px = 0;  // Image distance of the two keypoints.
  double min_depth = 0;         // Depth of the point in view `a`.
};

// Step 3's triangulation between two posed views (as Keyframe values).
class PairTriangulator {
 public:
  virtual ~PairTriangulator() = default;
  // New points from keypoints of `a` and `b` whose point_ids are unset,
  // within `bounds`.
  virtual std::vector<TriangulatedPair> Triangulate(
      const Keyframe& a, const Keyframe& b, const PairBounds& bounds) const = 0;
};

// Where the worker's results go, frame by frame, in processing order.
class RecoverySink {
 public:
  virtual ~RecoverySink() = default;
  // The outcome of one frame (written before the next frame is tried, and
  // before AddKeyframe for the same frame).
  virtual void FrameDone(const RecoveryTrigger& trigger,
                         const FrameRecovery& frame) = 0;
  // A recovered frame chosen as keyframe. Returns the map snapshot to go on
  // with (holding the keyframe once the owner applied it), or null to go on
  // with the current one.
  virtual MapSnapshot AddKeyframe(const RecoveryTrigger& trigger,
                                  Keyframe keyframe) = 0;
};

// Writes one outcome into `db`: a recovered frame's status, pose, time,
// keyframe flag and matches, or an unrecoverable frame's reason and time.
void WriteFrameRecovery(const FrameRecovery& frame, map_t map_id, Database* db);

class RecoveryWorker {
 public:
  // Throws CheckError unless options.Check() and the camera is valid.
  // Without a triangulator there are no walk points.
  RecoveryWorker(const RecoveryOptions& options, const Camera& camera,
                 const std::vector<double>& scale_factors,
                 std::shared_ptr<const PairTriangulator> triangulator = nullptr);

  // Recovers the frames before trigger.frame_id in `map` (a snapshot of the
  // trigger's map, which must hold its points) from the rows committed in
  // `db`, handing each outcome to `sink`.
  RecoveryReport Recover(const RecoveryTrigger& trigger, MapSnapshot map,
                         const Database& db, RecoverySink* sink) const;

 private:
  const RecoveryOptions options_;
  const TrackingCamera camera_;
  const std::shared_ptr<const PairTriangulator> triangulator_;
};

}  // namespace slamdb
