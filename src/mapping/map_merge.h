// Map merging (ORB-SLAM3's LoopClosing::MergeLocal, monocular): when a
// keyframe of the active map is recognized in an older map
// (loop_detection.h, DetectedMerge), every keyframe and point of the active
// map moves into the older one through the Sim(3) of the recognition, scale
// included, and the scene points the Sim(3) matched become one (the older
// map's). The caller then fuses duplicates around the keyframe and adjusts
// the welding window (the keyframe and its new neighbours) by local BA.
//
// The older map survives: its frame, its gauge keyframe, its ids. The
// database moves the merged map's rows itself (Database::WriteMapMerge);
// the moved points and keyframes are adopted by the surviving map's
// MapEditor as existing, so its MapDelta lists what changes after the move:
// positions and poses (all of them), the points made one as culled, their
// observations moved.
//
// Thread safety: none (the map owner's thread). Deterministic.
#pragma once

#include <vector>

#include "mapping/loop_detection.h"
#include "mapping/map_editor.h"

namespace slamdb {

struct MapMergeOptions {
  // Recognitions with fewer Sim(3) inliers are not merged (as loops are not
  // corrected: loop_correction.h).
  int min_inliers = 40;
  // After the welding BA, the rest of the merged map follows the welding
  // window by a pose graph (loop_correction.h, FollowWeldingWindow).
  bool follow_welding_window = true;

  bool Check() const { return min_inliers >= 0; }
};

struct MapMergeReport {
  bool merged = false;
  int moved_keyframes = 0;
  int moved_points = 0;
  int merged_points = 0;  // Sim(3) matches made one point.
  // The Sim(3)'s check by projection (DetectedMerge::check).
  int projection_matches = 0;
  int confirming_neighbors = 0;
};

// Moves `from` (the keyframe's map of `merge`, not the editor's) into the
// editor's map (merge.into_map_id). `from` is left as it was; the caller
// drops it. Preconditions: the two maps share no keyframe or point id.
MapMergeReport MergeMaps(const DetectedMerge& merge, const Map& from,
                         const MapMergeOptions& options, MapEditor* into);

}  // namespace slamdb
