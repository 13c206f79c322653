// The ledger entry of one input frame: everything the tracker learned about
// it, written to the database whatever happened (tracked or not). Plain value
// type; moved into the db writer's queue.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "features/keypoint.h"
#include "geometry/rigid3.h"
#include "scene/types.h"

namespace slamdb {

// Matches from this frame's keypoints to another frame's keypoints.
struct FrameMatches {
  frame_t other_frame_id = kInvalidFrameId;
  // "reference" (the frame initialization compared with), "keyframe" (the
  // reference keyframe), "recovery" (the neighbour used by recovery).
  std::string kind = "reference";
  std::vector<std::pair<int32_t, int32_t>> pairs;  // (this kp, other kp).
};

// A 2D-3D match: this frame's keypoint to a map point.
struct PointMatch {
  int32_t keypoint_idx = -1;
  point3d_t point_id = kInvalidPoint3dId;
};

struct FrameRecord {
  frame_t frame_id = kInvalidFrameId;
  camera_t camera_id = 1;
  double timestamp = 0;
  std::string image_path;  // As given by the dataset (relative to its root).

  FrameStatus status = FrameStatus::kLost;
  FailureReason reason = FailureReason::kNotInitialized;
  map_t map_id = kInvalidMapId;  // kInvalidMapId when not in any map.

  std::optional<Rigid3d> rough_cam_from_world;  // Prediction used for matching.
  std::optional<Rigid3d> cam_from_world;        // Final pose.

  int num_matched_points = 0;
  double track_ms = 0;  // Total time spent on this frame by the tracker.
  double extract_ms = 0;  // Feature extraction part of track_ms.
  bool is_keyframe = false;
  // The keyframe the tracker related this frame to (kInvalidFrameId: none).
  frame_t reference_keyframe_id = kInvalidFrameId;

  std::vector<Keypoint> keypoints;
  std::vector<uint8_t> descriptors;  // keypoints.size() * kDescriptorBytes.
  std::vector<FrameMatches> frame_matches;
  std::vector<PointMatch> point_matches;
};

}  // namespace slamdb
