// The atlas (ORB-SLAM3's Atlas): every map of the run by id, one of them
// active, each with the bookkeeping local mapping keeps for it.
//
// Thread safety: none; owned by the map owner (LocalMapper).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <unordered_map>
#include <vector>

#include "mapping/mapping_context.h"
#include "scene/map.h"

namespace slamdb {

// A point created by triangulation, watched by MapPointCulling until it is
// old enough. created_index is MapEntry::num_keyframes_inserted when it was
// made (ORB-SLAM's mnFirstKFid, counted per map).
struct RecentPoint {
  point3d_t point_id = kInvalidPoint3dId;
  int64_t created_index = 0;
};

// One map and local mapping's state for it.
struct MapEntry {
  explicit MapEntry(Map m) : map(std::move(m)) {}

  Map map;
  // The map's first keyframe: fixed in local BA (the gauge), never culled.
  frame_t first_keyframe = kInvalidFrameId;
  // Keyframes inserted so far, the initial ones included (a counter that
  // never goes down when keyframes are culled).
  int64_t num_keyframes_inserted = 0;
  // Points still watched by MapPointCulling, oldest first.
  std::vector<RecentPoint> recent_points;
  // Point id -> the point it was merged into. Proposals made from an older
  // snapshot may name merged points; Resolve() follows this.
  std::unordered_map<point3d_t, point3d_t> replaced_by;
  KeypointGridCache grids;

  // The live point `point_id` stands for now (following merges), or
  // kInvalidPoint3dId when it was culled.
  point3d_t Resolve(point3d_t point_id) const;
};

class Atlas {
 public:
  // Adds a map (id not yet in the atlas, at least one keyframe) and makes it
  // the active one. Older maps stay.
  MapEntry& AddMap(Map map);

  bool HasMap(map_t map_id) const { return maps_.count(map_id) > 0; }
  MapEntry& entry(map_t map_id);
  const MapEntry& entry(map_t map_id) const;
  // Null before the first map.
  MapEntry* active();
  const MapEntry* active() const;
  map_t active_map_id() const { return active_; }
  // Map ids ascending.
  std::vector<map_t> MapIds() const;
  size_t NumMaps() const { return maps_.size(); }

  // Makes a map of the atlas the active one (the tracker relocalized in it).
  void Activate(map_t map_id);
  // Map `from` was merged into `into` (its content moved there): `from`
  // leaves the atlas and `into` becomes the active map.
  void RetireMerged(map_t from, map_t into);
  // The map of the atlas that `map_id` lives on in: itself, or the map it
  // was merged into (following merges); kInvalidMapId when unknown.
  map_t Survivor(map_t map_id) const;

 private:
  std::map<map_t, std::unique_ptr<MapEntry>> maps_;
  std::map<map_t, map_t> merged_into_;
  map_t active_ = kInvalidMapId;
};

}  // namespace slamdb
