// ORB-SLAM's Tracking::NeedNewKeyFrame for a monocular camera: a tracked
// frame becomes a keyframe when enough frames passed since the last one (or
// local mapping is idle) and it tracks clearly fewer points than its
// reference keyframe, but still enough to be useful.
//
// Pure functions; deterministic.
#pragma once

#include <limits>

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
  // Not in ORB-SLAM: a frame that still tracks at least weak_ratio times the
  // points the reference keyframe tracks becomes a keyframe only once the
  // camera has moved, since that keyframe, by min_baseline_depth_ratio times
  // the median depth of the frame's points (0: no such test). Triangulation
  // asks the same baseline of a pair (PointCreationOptions): with less, the
  // points at the scene's depth stay under the 1.15-degree parallax gate and
  // only nearer ones can be made, and where the camera only turns those are
  // mostly on moving objects. On vamr_desk, where a hand moves the board that
  // fills half the view while the camera mostly turns, those keyframes
  // triangulated the board's and the desk's features at depths 2-20x apart
  // and tracking then followed the wrong ones (the map shrank 24x; with 0.02
  // and PointCreationOptions' 0.02, 1.33x; docs/robustness.md).
  double min_baseline_depth_ratio = 0.02;
  double weak_ratio = 0.5;
  // Not in ORB-SLAM: a frame with fewer keypoints than min_keypoint_share
  // times its reference keyframe's is degraded (blur, darkness, noise or an
  // occluder took detail away) and becomes a keyframe only while the map is
  // young or tracking is close to lost, with fewer than
  // degraded_max_inliers inliers (0: no such test). Its points would be
  // triangulated from imprecise keypoints and tracking after the
  // degradation would follow them instead of the map before it: vamr_desk
  // with blur:221:45:6 (1,200-1,300 keypoints of 1,500, 160-340 inliers) made
  // 4 keyframes in the blur, and frames 0-389 ended 57 mm off against 3 mm
  // without them. On a drive the view leaves the reference keyframe's
  // within a second: kitti00_200 with blur:60:14:6 (60 inliers at its
  // first blurred frame, 33 five frames later) was lost without keyframes.
  double min_keypoint_share = 0.9;
  int degraded_max_inliers = 90;
  // Not in ORB-SLAM (monocular): a frame tracking fewer than
  // critical_inliers inliers is a keyframe even while local mapping is busy
  // (it queues behind the running step); 0: no such rule. Only threaded runs
  // change: in --sequential mapping is always idle. Threaded kitti00_200
  // fed as fast as possible makes a keyframe of about one frame in three
  // (local mapping 32 ms a keyframe, the tracker 8 ms a frame), and a
  // textured object crossing a third of the view took the tracker down in
  // 4-5 of 10 runs; with 50, 1-3 of 10 (docs/robustness.md). Plain runs
  // have at most a few frames under 50.
  int critical_inliers = 50;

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
  // Distance between the frame's and the reference keyframe's centres over
  // the median depth of the frame's matched points; infinity when unknown.
  double baseline_depth_ratio = std::numeric_limits<double>::infinity();
  // The map has fewer keyframes than tracking needs to keep it when lost
  // (TrackerOptions::min_keyframes_to_keep_map): it is not held back by the
  // baseline test, it must grow to be kept (a blurred stretch's new map was
  // dropped as too young otherwise).
  bool young_map = false;
  // The frame's keypoints over the reference keyframe's; 1 when unknown.
  double keypoint_share = 1;
};

// Whether the frame becomes a keyframe. No keyframe within max_frames of a
// relocalization once the map has more than max_frames keyframes (ORB-SLAM),
// nor from a frame that tracks well but has moved too little, nor from a
// degraded frame (above).
bool NeedNewKeyframe(const KeyframeDecisionInput& input,
                     const KeyframeDecisionOptions& options);

}  // namespace slamdb
