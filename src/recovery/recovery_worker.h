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
// The worker changes nothing: it reads the database and the map snapshot it
// is given and returns what the caller should write.
//
// Thread safety: Recover() is const and may run in any one thread at a time
// with its own read-only Database connection.
#pragma once

#include <string>
#include <vector>

#include "db/database.h"
#include "estimators/projection.h"
#include "recovery/frame_registration.h"
#include "scene/map.h"

namespace slamdb {

struct RecoveryOptions {
  FrameRegistrationOptions registration;
  // The walk back ends after this many failed frames in a row.
  int max_consecutive_failures = 30;

  bool Check() const;
};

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
  double recover_ms = 0;
  std::vector<PointMatch> point_matches;  // Inliers, when recovered.
  FrameMatches neighbor_matches;          // kind "recovery".
  frame_t best_keyframe = kInvalidFrameId;
};

struct RecoveryReport {
  RecoveryTrigger trigger;
  std::vector<FrameRecovery> frames;  // In processing order (ids descending).
  int num_recovered = 0;
  int num_failed = 0;
  bool stopped_after_failures = false;
  double total_ms = 0;

  // One line for the recovery_end event.
  std::string Summary() const;
};

class RecoveryWorker {
 public:
  // Throws CheckError unless options.Check() and the camera is valid.
  RecoveryWorker(const RecoveryOptions& options, const Camera& camera,
                 const std::vector<double>& scale_factors);

  // Recovers the frames before trigger.frame_id in `map` (the trigger's map,
  // which must hold its points) from the rows committed in `db`.
  RecoveryReport Recover(const RecoveryTrigger& trigger, const Map& map,
                         const Database& db) const;

 private:
  const RecoveryOptions options_;
  const TrackingCamera camera_;
};

}  // namespace slamdb
