// A 3-D map point as stored in the database.
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "scene/frame_record.h"
#include "scene/types.h"

namespace slamdb {

struct MapPointRecord {
  point3d_t point_id = kInvalidPoint3dId;
  map_t map_id = kInvalidMapId;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // World frame.
  PointOrigin origin = PointOrigin::kTracking;
  frame_t created_frame_id = kInvalidFrameId;
  std::array<uint8_t, kDescriptorBytes> descriptor{};  // Representative.
  bool culled = false;
};

struct Observation {
  point3d_t point_id = kInvalidPoint3dId;
  frame_t frame_id = kInvalidFrameId;
  int32_t keypoint_idx = -1;
};

struct EventRecord {
  EventType type = EventType::kInit;
  frame_t frame_id = kInvalidFrameId;
  map_t map_id = kInvalidMapId;
  std::string detail;  // Free text, e.g. "frames 0-140" for a recovery.
};

struct MapRecord {
  map_t map_id = kInvalidMapId;
  frame_t created_frame_id = kInvalidFrameId;
  MapReason reason = MapReason::kInit;
};

// A map merge (the history the database keeps): map `from_map_id` was
// recognized in map `into_map_id` by keyframe `frame_id` (of the merged map)
// against keyframe `into_keyframe_id`, and all of it moved into that map
// through `into_from_from` (x_into_world = s R x_from_world + t).
struct MapMergeRecord {
  map_t from_map_id = kInvalidMapId;
  map_t into_map_id = kInvalidMapId;
  frame_t frame_id = kInvalidFrameId;
  frame_t into_keyframe_id = kInvalidFrameId;
  Sim3d into_from_from;
  int num_inliers = 0;
};

}  // namespace slamdb
