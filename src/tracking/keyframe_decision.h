// ORB-SLAM's Tracking::NeedNewKeyFrame for a monocular camera: a tracked
// frame becomes a keyframe when enough frames passed since the last one (or
// local mapping is idle) and it tracks clearly fewer points than its
// reference keyframe, but still enough to be useful.
//
// Pure functions; deterministic.
#pragma once

#include "scene/map.h"
#include "scene/types.h"

namespace slamdb {

struct KeyframeDecisionOptions {
  // ORB-SLAM's mMaxFrames (= the frame rate) and mMinFrames (0): a keyframe
  // is due after more than max_frames frames, or after min_frames when
  // local mapping is idle ...
  int max_frames = 30;
  int min_frames = 0;
  // ... if the frame tracks fewer than ref_ratio times the points the
  // reference keyframe tracks (ORB-SLAM monocular: 0.9) and more than
  // min_inliers points (ORB-SLAM: 15).
  double ref_ratio = 0.9;
  int min_inliers = 15;
  // Reference keyframe points count when seen by at least this many
  // keyframes (ORB-SLAM: 3, or 2 while the map has at most 2 keyframes).
  int min_observations = 3;

  bool Check() const;
};

struct KeyframeDecisionInput {
  frame_t frame_id = kInvalidFrameId;
  frame_t last_keyframe_id = kInvalidFrameId;
  // kInvalidFrameId when the map never relocalized.
  frame_t last_relocalization_id = kInvalidFrameId;
  int num_keyframes_in_map = 0;
  int num_inliers = 0;
  // CountTrackedPoints of the reference keyframe.
  int reference_tracked_points = 0;
  bool mapping_idle = true;
  // Tracked with fewer inliers than tracking normally needs (from the
  // predicted pose): the ratio test is waived, the map needs points here.
  bool weak_tracking = false;
};

// Whether the frame becomes a keyframe. No keyframe within max_frames of a
// relocalization once the map has more than max_frames keyframes (ORB-SLAM).
bool NeedNewKeyframe(const KeyframeDecisionInput& input,
                     const KeyframeDecisionOptions& options);

// ORB-SLAM's KeyFrame::TrackedMapPoints(min_observations): the keyframe's
// points in `map` seen by at least `min_observations` keyframes, each point
// credited `extra_observations` more (1 for a keyframe proposed but not yet
// in the map, whose own observations are missing).
int CountTrackedPoints(const Map& map, const Keyframe& keyframe,
                       int min_observations, int extra_observations = 0);

}  // namespace slamdb
