// The map merges of a run, as the frame writes must know them: the tracker
// and the recovery worker may hand over a frame of a map that local mapping
// has just merged into another (they worked from an older snapshot). Such a
// frame is written in the surviving map, its poses moved by the merge.
//
// Thread safety: callers hold mutex(). The caller that pushes a merge's
// database writes and the callers that push frame rows hold it around Add /
// Survivor and their push, so every frame row lands either before the
// merge's rows move (and is moved with them) or after it, already in the
// surviving map.
#pragma once

#include <map>
#include <utility>

#include "geometry/rigid3.h"
#include "scene/frame_record.h"
#include "util/mutex.h"

namespace slamdb {

class MergedMaps {
 public:
  Mutex& mutex() RETURN_CAPABILITY(mutex_) { return mutex_; }

  // Map `from` went into `into` through `into_from_from`. Caller holds
  // mutex().
  void Add(map_t from, map_t into, const Sim3d& into_from_from) REQUIRES(mutex_);
  // Where rows of `map_id` belong now, and the move of their poses
  // (map_id itself and the identity when it was not merged). Caller holds
  // mutex().
  std::pair<map_t, Sim3d> Survivor(map_t map_id) const REQUIRES(mutex_);
  // A pose in map `map_id` as a pose in its surviving map, which it returns.
  // Caller holds mutex().
  map_t MoveToSurvivor(map_t map_id, Rigid3d* cam_from_world) const REQUIRES(mutex_);
  // The record's map and poses (final and rough) in the surviving map.
  // Caller holds mutex().
  void MoveToSurvivor(FrameRecord* record) const REQUIRES(mutex_);

 private:
  Mutex mutex_;
  // Merged map -> (the map it went into, that map from it).
  std::map<map_t, std::pair<map_t, Sim3d>> merged_ GUARDED_BY(mutex_);
};

}  // namespace slamdb
