#include "mapping/map_merge.h"

#include <algorithm>

#include "util/check.h"

namespace slamdb {

MapMergeReport MergeMaps(const DetectedMerge& merge, const Map& from,
                         const MapMergeOptions& options, MapEditor* into) {
  THROW_CHECK(options.Check());
  const Map& map = into->map();
  THROW_CHECK_EQ(map.id(), merge.into_map_id);
  THROW_CHECK_NE(from.id(), map.id());
  MapMergeReport report;
  if (merge.match.num_inliers < options.min_inliers) return report;
  const Sim3d& s = merge.into_from_from;

  // Points first (without observations), then the keyframes that observe
  // them: Map::AddKeyframe registers the observations. Adopted: their rows
  // exist and the database moves them (Database::WriteMapMerge).
  std::vector<point3d_t> point_ids;
  for (const auto& [id, point] : from.points()) point_ids.push_back(id);
  std::sort(point_ids.begin(), point_ids.end());
  for (point3d_t pid : point_ids) {
    THROW_CHECK_MSG(!map.HasPoint(pid), "point " << pid << " in both maps");
    MapPoint point = from.point(pid);
    point.observations.clear();
    point.position = s * point.position;
    into->AdoptPoint(std::move(point));
  }
  for (frame_t id : from.KeyframeIds()) {
    THROW_CHECK_MSG(!map.HasKeyframe(id), "keyframe " << id << " in both maps");
    Keyframe keyframe = from.keyframe(id);
    keyframe.cam_from_world = MovePose(keyframe.cam_from_world, s);
    into->AdoptKeyframe(std::move(keyframe));
  }
  report.moved_keyframes = static_cast<int>(from.NumKeyframes());
  report.moved_points = static_cast<int>(point_ids.size());
  // Normals and distance ranges in the new scale.
  for (point3d_t pid : point_ids) {
    if (map.HasPoint(pid) && !map.point(pid).observations.empty()) {
      into->UpdateNormalAndDepth(pid);
    }
  }
  // The scene points seen in both maps become the older map's.
  for (const auto& [moved, kept] : merge.match.point_matches) {
    if (moved == kept || !map.HasPoint(moved) || !map.HasPoint(kept)) continue;
    into->MergePoints(moved, kept);
    ++report.merged_points;
  }
  report.projection_matches = merge.check.matches;
  report.confirming_neighbors = merge.check.confirming_neighbors;
  report.merged = true;
  return report;
}

}  // namespace slamdb
