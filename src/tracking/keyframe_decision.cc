#include "tracking/keyframe_decision.h"

#include <algorithm>

#include "util/check.h"

namespace slamdb {

bool KeyframeDecisionOptions::Check() const {
  return max_frames >= 0 && min_frames >= 0 && ref_ratio > 0 &&
         min_inliers >= 0 && min_observations >= 1 && min_baseline_depth_ratio >= 0 &&
         weak_ratio >= 0 && weak_ratio <= 1 && min_keypoint_share >= 0 &&
         min_keypoint_share <= 1 && degraded_max_inliers >= 0 && critical_inliers >= 0;
}

bool NeedNewKeyframe(const KeyframeDecisionInput& input,
                     const KeyframeDecisionOptions& options) {
  THROW_CHECK(options.Check());
  if (input.last_relocalization_id != kInvalidFrameId &&
      input.frame_id < input.last_relocalization_id + options.max_frames &&
      input.num_keyframes_in_map > options.max_frames) {
    return false;
  }
  const frame_t since_last = input.frame_id - input.last_keyframe_id;
  const bool due = since_last >= options.max_frames;
  const bool idle_due = (input.mapping_idle || input.num_inliers < options.critical_inliers) &&
                        since_last >= options.min_frames;
  const bool weak = (input.weak_tracking ||
                     input.num_inliers <
                         options.ref_ratio * input.reference_tracked_points) &&
                    input.num_inliers > options.min_inliers;
  const bool moved_too_little =
      options.min_baseline_depth_ratio > 0 && !input.weak_tracking &&
      !input.young_map &&
      input.baseline_depth_ratio < options.min_baseline_depth_ratio &&
      input.num_inliers >= options.weak_ratio * input.reference_tracked_points;
  const bool degraded = !input.young_map && input.keypoint_share < options.min_keypoint_share &&
                        input.num_inliers >= options.degraded_max_inliers;
  return (due || idle_due) && weak && !moved_too_little && !degraded;
}


}  // namespace slamdb
