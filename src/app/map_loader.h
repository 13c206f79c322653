// Rebuilds a map from the database rows (keyframes, live points,
// observations), for tools that work on a finished run (slamdb_recover).
#pragma once

#include <vector>

#include "db/database.h"
#include "scene/map.h"

namespace slamdb {

// Map `map_id` as the run left it: its keyframes (frames flagged keyframe,
// with their final poses and stored features), its points that were not
// culled, and the observations of those points by those keyframes; normals
// and depth ranges are recomputed with `scale_factors` (the run's pyramid).
// Points no keyframe observes are left out. Throws InputError naming the
// database for an observation of a keypoint the frame does not have.
Map LoadMap(const Database& db, map_t map_id,
            const std::vector<double>& scale_factors);

}  // namespace slamdb
