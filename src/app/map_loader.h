// A map and its rows: LoadMap rebuilds a map from the database (keyframes,
// live points, observations) for a resumed run, slamdb_run --map and
// slamdb_recover; WriteMapDelta writes one change of local mapping back.
#pragma once

#include <map>
#include <vector>

#include "db/database.h"
#include "scene/map.h"
#include "scene/map_proposal.h"

namespace slamdb {

// Map `map_id` as the run left it: its keyframes (frames flagged keyframe,
// with their final poses and stored features), its points that were not
// culled, and the observations of those points by those keyframes; normals
// and depth ranges are recomputed with `scale_factors` (the run's pyramid).
// Points no keyframe observes are left out. Throws InputError naming the
// database for an observation of a keypoint the frame does not have.
Map LoadMap(const Database& db, map_t map_id,
            const std::vector<double>& scale_factors);

// Every map of the database (all runs) with its number of keyframes, which
// may be 0.
std::map<map_t, int> KeyframesPerMap(const Database& db);

// The rows of one map change: points upserted and culled, observations
// added and erased, keyframe flags and moved keyframe poses (the caller
// wraps it in a transaction).
void WriteMapDelta(const MapDelta& delta, Database* db);

}  // namespace slamdb
