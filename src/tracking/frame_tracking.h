// Frame-to-frame tracking, the first step of ORB-SLAM's Tracking::Track:
// the constant-velocity motion model (points of the last frame projected
// into the predicted view) and its fallback, matching against the reference
// keyframe. Both end with a motion-only pose optimization; the local map
// step (local_map.h) follows either.
//
// Pure functions over an immutable map; deterministic.
#pragma once

#include "estimators/bundle_adjustment.h"
#include "features/matcher.h"
#include "scene/map.h"
#include "scene/types.h"
#include "estimators/projection.h"
#include "tracking/tracked_frame.h"

namespace slamdb {

// The outcome of one tracking stage.
struct StageResult {
  bool success = false;
  // kTooFewMatches when matching found fewer than the stage's minimum,
  // kTrackingFailed when the pose optimization kept too few inliers.
  FailureReason reason = FailureReason::kNone;
  int num_matches = 0;  // Before the pose optimization.
  int num_inliers = 0;  // After it.
};

// ORB-SLAM's TrackWithMotionModel (monocular).
struct MotionModelOptions {
  // Search radius in pixels at octave 0 around each projected point
  // (scaled by scale_factor^octave of the last frame's keypoint) ...
  double radius_px = 15;
  // ... and the radius of the second search when the first found fewer
  // than min_matches.
  double retry_radius_px = 30;
  int min_matches = 20;
  // Candidate keypoints have the last keypoint's octave +- this.
  int octave_range = 1;
  int max_distance = kThHigh;
  bool check_orientation = true;
  int min_inliers = 10;

  bool Check() const;
};

// ORB-SLAM's TrackReferenceKeyFrame, with brute-force descriptor matching
// standing in for the bag-of-words search.
struct ReferenceKeyframeOptions {
  double nn_ratio = 0.7;
  int max_distance = kThLow;
  bool check_orientation = true;
  int min_matches = 15;
  int min_inliers = 10;

  bool Check() const;
};

// Matches the points the last frame observed (positions from `map`; points
// gone from the map are skipped) to the frame's keypoints around their
// projections under frame->cam_from_world (the prediction), then refines
// the pose. Replaces the frame's matches.
StageResult TrackWithMotionModel(const Map& map, const TrackedFrame& last_frame,
                                 const TrackingCamera& camera,
                                 const MotionModelOptions& options,
                                 const PoseOptimizationOptions& pose_options,
                                 TrackedFrame* frame);

// Matches the frame's descriptors to those of the keyframe's keypoints that
// observe points of `map`, then refines frame->cam_from_world (the initial
// pose, e.g. the last frame's) on them. Replaces the frame's matches.
// `keyframe` need not be in `map` (a keyframe proposed but not applied yet).
StageResult TrackReferenceKeyframe(const Map& map, const Keyframe& keyframe,
                                   const TrackingCamera& camera,
                                   const ReferenceKeyframeOptions& options,
                                   const PoseOptimizationOptions& pose_options,
                                   TrackedFrame* frame);

// The power motion^factor of a pose increment on SE(3) (exp(factor *
// log(motion))): ScaleMotion(m, 2) = m * m, ScaleMotion(m, 0.5) twice = m.
// Turns the velocity over a gap of frames into a per-frame one and back.
Rigid3d ScaleMotion(const Rigid3d& motion, double factor);

}  // namespace slamdb
