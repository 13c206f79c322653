// The one door through which local mapping changes a Map: every mutation
// goes through a MapEditor, which journals what it touches and turns the
// journal into the MapDelta of the proposal being processed (for the
// database). It also holds the one conversion MapPoint -> MapPointRecord.
//
// Journal semantics: the editor remembers the state of each point,
// observation and keyframe before it first touched it, and Finish() compares
// that with the final state. So a point created and culled within one
// Process() does not appear at all, and an observation moved from one
// keypoint to another of the same keyframe appears as added (an upsert).
//
// Thread safety: none (the map owner's thread).
#pragma once

#include <map>
#include <optional>
#include <set>
#include <unordered_map>
#include <utility>
#include <vector>

#include "scene/map.h"
#include "scene/map_point.h"
#include "scene/map_proposal.h"

namespace slamdb {

// The database record of a map point of map `map_id`.
MapPointRecord ToMapPointRecord(const MapPoint& point, map_t map_id);

class MapEditor {
 public:
  // `map` must outlive the editor. `scale_factors` (scale_factor^l) is what
  // UpdateNormalAndDepth needs.
  MapEditor(Map* map, const std::vector<double>& scale_factors);

  const Map& map() const { return *map_; }

  // Reports every keyframe, point and observation already in the map as new
  // (for a freshly adopted initial map).
  void MarkAllAsNew();

  // Map mutations, as the Map functions of the same name.
  void AddKeyframe(Keyframe keyframe);
  void AddPoint(MapPoint point);
  // The same for a point or keyframe the database already holds (moved in
  // from another map by a merge, whose rows the database moves itself): it
  // is journaled as existing, with the observations it brings, so the delta
  // lists only what changes afterwards (its new position or pose, points
  // merged away as culled, observations moved or erased).
  void AdoptPoint(MapPoint point);
  void AdoptKeyframe(Keyframe keyframe);
  void AddObservation(point3d_t point_id, frame_t frame_id,
                      int32_t keypoint_idx);
  void ErasePoint(point3d_t point_id);
  // Erases the observation; then, if the point has fewer than
  // `min_remaining` observations left, erases the point too (ORB-SLAM's
  // MapPoint::EraseObservation culls points left with <= 2). Returns true
  // when the point was erased.
  bool EraseObservation(point3d_t point_id, frame_t frame_id,
                        int min_remaining = 1);
  // Erases the keyframe; every point it observed loses that observation and
  // is erased when fewer than `min_remaining` observations are left.
  void EraseKeyframe(frame_t frame_id, int min_remaining = 1);
  // Map::MergePoints, then refreshes the survivor's descriptor, normal and
  // depth range. Remembered in merges().
  void MergePoints(point3d_t from, point3d_t into);
  void SetPointPosition(point3d_t point_id, const Eigen::Vector3d& position);
  void SetKeyframePose(frame_t frame_id, const Rigid3d& cam_from_world);
  // What moves keyframes from here on is a correction (a loop's pose graph,
  // the global BA after it): the delta names every keyframe it moved with
  // its pose before (MapDelta::corrected_keyframes). Only the first call of
  // an edit counts.
  void BeginCorrection();
  void UpdateDescriptor(point3d_t point_id);
  void UpdateNormalAndDepth(point3d_t point_id);

  // (from, into) of every MergePoints call, in order.
  const std::vector<std::pair<point3d_t, point3d_t>>& merges() const {
    return merges_;
  }
  // Keyframes erased through this editor, in order.
  const std::vector<frame_t>& erased_keyframes() const {
    return erased_keyframes_;
  }

  // The net changes since construction, ids ascending (new_keyframes in
  // insertion order):
  // - upserted_points: every live point created or changed (final values);
  //   culled_points: points that existed before and are gone now.
  // - added_observations: observations that are new or now at another
  //   keypoint (an upsert keyed by (point, keyframe));
  //   erased_observations: (point, keyframe) pairs that existed before and
  //   are gone now, including those of culled points and erased keyframes.
  // - new_keyframes / erased_keyframes (a keyframe added and erased within
  //   the edit is in neither); keyframe_poses: the final pose of every live
  //   keyframe added or moved; corrected_keyframes: those of them a
  //   correction moved, with their poses when it began.
  // The lists are disjoint, so they can be applied in any order, except
  // that a point must be upserted before observations naming it are added.
  MapDelta Finish() const;

 private:
  void TouchPoint(point3d_t point_id);
  void TouchObservation(point3d_t point_id, frame_t frame_id);
  // Touches every observation of a point.
  void TouchObservationsOf(point3d_t point_id);
  // The keypoint at which `frame_id` observes `point_id`, or -1.
  int32_t CurrentKeypoint(point3d_t point_id, frame_t frame_id) const;

  Map* map_;
  std::vector<double> scale_factors_;
  // Point id -> whether it existed before the editor touched it.
  std::unordered_map<point3d_t, bool> point_existed_;
  // (point, keyframe) -> keypoint before the first touch (-1: none).
  std::map<std::pair<point3d_t, frame_t>, int32_t> observation_before_;
  std::vector<frame_t> new_keyframes_;
  std::vector<frame_t> erased_keyframes_;
  std::set<frame_t> moved_keyframes_;
  std::vector<std::pair<point3d_t, point3d_t>> merges_;
  // Every keyframe's pose when BeginCorrection was called.
  std::optional<std::map<frame_t, Rigid3d>> pre_correction_poses_;
};

}  // namespace slamdb
