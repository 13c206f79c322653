// Map point culling and redundant keyframe culling (ORB-SLAM's
// LocalMapping::MapPointCulling and KeyFrameCulling, monocular).
//
// Thread safety: none (mutates the map through the editor).
#pragma once

#include <cstdint>
#include <vector>

#include "mapping/atlas.h"
#include "mapping/map_editor.h"
#include "mapping/mapping_context.h"

namespace slamdb {

struct PointCullingOptions {
  // A recent point whose found / visible ratio drops below this is culled.
  double min_found_ratio = 0.25;
  // Once this many keyframes were inserted after the point's ...
  int observation_check_after = 2;
  // ... it is culled if it has at most this many observations (monocular 2).
  int max_observations_to_cull = 2;
  // After this many keyframes the point is no longer watched.
  int watch_keyframes = 3;

  bool Check() const;
};

// MapPointCulling over `recent` (points made by triangulation), given the
// insertion index of the current keyframe (MapEntry::num_keyframes_inserted
// counts it). Points no longer in the map leave the list; culled points are
// erased from the map. Returns the culled point ids in list order.
std::vector<point3d_t> CullRecentPoints(int64_t current_index,
                                        const PointCullingOptions& options,
                                        std::vector<RecentPoint>* recent,
                                        MapEditor* editor);

struct KeyframeCullingOptions {
  // A keyframe is redundant when more than this share of its points are each
  // seen by at least min_other_observers other keyframes at the same or a
  // finer scale (octave <= its own + octave_slack; ORB-SLAM: 1).
  double redundant_ratio = 0.9;
  int min_other_observers = 3;
  int octave_slack = 1;
  // At most this many covisible keyframes are examined per call.
  int max_checked_keyframes = 100;

  bool Check() const;
};

// Whether keyframe `frame_id` is redundant in the above sense.
bool IsRedundantKeyframe(const Map& map, frame_t frame_id,
                         const KeyframeCullingOptions& options);

// KeyFrameCulling: examines the covisible keyframes of `current_keyframe`
// (never the current one, never `protected_keyframe`, the map's first) and
// erases the redundant ones; their points lose those observations and are
// erased when fewer than `min_observations_after_erase` remain. Returns the
// erased keyframe ids in the order examined.
std::vector<frame_t> CullRedundantKeyframes(
    frame_t current_keyframe, frame_t protected_keyframe,
    const MappingContext& context, const KeyframeCullingOptions& options,
    int min_observations_after_erase, MapEditor* editor);

}  // namespace slamdb
