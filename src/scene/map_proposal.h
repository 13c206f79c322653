// What the stages of the SLAM pipeline hand each other. The tracker and the
// recovery worker never change a map: they send proposals to the map owner
// (mapping), which applies them and publishes immutable snapshots; each change
// it makes comes back as a MapDelta that the app writes to the database.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "scene/map.h"
#include "scene/map_point.h"
#include "scene/types.h"

namespace slamdb {

// A frame as the tracker sees it. features is null for an unreadable image.
struct Frame {
  frame_t id = kInvalidFrameId;
  double timestamp = 0;
  std::string image_path;
  std::shared_ptr<const FrameFeatures> features;
  double extract_ms = 0;
};

// Hands out map point and map ids. Thread-safe (atomic counters); one per
// run, shared by the tracker, the mapper and the recovery worker.
class IdSource {
 public:
  explicit IdSource(point3d_t first_point_id = 0, map_t first_map_id = 0)
      : next_point_(first_point_id), next_map_(first_map_id) {}
  point3d_t NewPointId() { return next_point_++; }
  map_t NewMapId() { return next_map_++; }
  // Ids from here on are at least these (a resumed run continues the ids
  // of its database).
  void Reserve(point3d_t next_point_id, map_t next_map_id) {
    if (next_point_ < next_point_id) next_point_ = next_point_id;
    if (next_map_ < next_map_id) next_map_ = next_map_id;
  }

 private:
  std::atomic<point3d_t> next_point_;
  std::atomic<map_t> next_map_;
};

// An immutable view of one map, safe to read from any thread.
using MapSnapshot = std::shared_ptr<const Map>;

// A freshly initialized map (two keyframes and their points, already
// bundle-adjusted and scaled to median depth 1). map.id() comes from
// IdSource. Replaces the active map; older maps stay in the atlas.
struct InitialMapProposal {
  Map map{kInvalidMapId};
  MapReason reason = MapReason::kInit;
};

// A new keyframe for the active map. keyframe.point_ids hold the tracker's
// inlier matches to existing points of that map.
struct KeyframeProposal {
  map_t map_id = kInvalidMapId;
  Keyframe keyframe;
};

// Tracking statistics for point culling (ORB-SLAM's IncreaseVisible /
// IncreaseFound): points that were in a tracked frame's view, and those the
// frame matched as inliers.
struct PointStatsProposal {
  map_t map_id = kInvalidMapId;
  std::vector<point3d_t> visible;
  std::vector<point3d_t> found;
};

using MapProposal =
    std::variant<InitialMapProposal, KeyframeProposal, PointStatsProposal>;

// The changes one proposal made to a map, for the database.
struct MapDelta {
  map_t map_id = kInvalidMapId;
  // Points created or moved (positions after bundle adjustment).
  std::vector<MapPointRecord> upserted_points;
  // Points removed from the map (kept in the database, marked culled).
  std::vector<point3d_t> culled_points;
  std::vector<Observation> added_observations;
  std::vector<std::pair<point3d_t, frame_t>> erased_observations;
  // Keyframes added (in order), removed as redundant, and keyframe poses
  // changed by bundle adjustment.
  std::vector<frame_t> new_keyframes;
  std::vector<frame_t> erased_keyframes;
  std::vector<std::pair<frame_t, Rigid3d>> keyframe_poses;
  // Of those, the keyframes a correction (loop, global BA) moved, with
  // their poses before it (local BA of the same keyframe came first).
  std::vector<std::pair<frame_t, Rigid3d>> corrected_keyframes;

  bool empty() const {
    return upserted_points.empty() && culled_points.empty() &&
           added_observations.empty() && erased_observations.empty() &&
           new_keyframes.empty() && erased_keyframes.empty() &&
           keyframe_poses.empty();
  }
};

}  // namespace slamdb
