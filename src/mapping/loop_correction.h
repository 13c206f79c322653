// Loop correction (ORB-SLAM's LoopClosing::CorrectLoop, without its global
// bundle adjustment): a detected loop (loop_detection.h) moves the new
// keyframe and its covisible keyframes to where the loop says they are, the
// points both sides observe are merged, and a Sim(3) pose graph over every
// keyframe of the map (estimators/pose_graph.h; ORB-SLAM's essential graph:
// each keyframe to its best covisible older keyframe, covisibility edges of
// min_essential_weight shared points or more, and the new loop links) spreads
// the correction, scale included, along the path. The loop keyframe stays
// fixed. Points then follow their first observing keyframe (a similarity,
// so the scale of the drifted part is restored too).
//
// All changes go through the MapEditor, so they reach the database as one
// MapDelta. Deterministic.
#pragma once

#include <unordered_map>
#include <vector>

#include "estimators/pose_graph.h"
#include "mapping/loop_detection.h"
#include "mapping/map_editor.h"

namespace slamdb {

struct LoopCorrectionOptions {
  // Covisibility edges of the pose graph (ORB-SLAM: 100 shared points).
  int min_essential_weight = 100;
  // Loops with fewer Sim(3) inliers are reported, not corrected (ORB-SLAM
  // asks 40 matches of the loop side's points before it corrects).
  int min_inliers = 40;
  PoseGraphOptions pose_graph;

  bool Check() const {
    return min_essential_weight >= 1 && min_inliers >= 0 && pose_graph.Check();
  }
};

struct LoopCorrectionReport {
  bool corrected = false;
  int keyframes = 0;        // In the pose graph.
  int moved_keyframes = 0;  // Before the graph: the keyframe's side.
  int edges = 0;
  int loop_edges = 0;
  int merged_points = 0;
  PoseGraphSummary pose_graph;
};

// Preconditions: both keyframes of `loop` are in the editor's map.
LoopCorrectionReport CorrectLoop(const DetectedLoop& loop,
                                 const LoopCorrectionOptions& options,
                                 MapEditor* editor);

// After a merge's welding BA (ORB-SLAM3's MergeLocal, its essential graph
// optimization): the welding BA moved the keyframes around the merge, and the
// rest of the merged map should follow them. A Sim(3) pose graph over every
// keyframe of the editor's map, with the edges CorrectLoop uses taken from
// `before` (camera from world before the welding BA, for the keyframes it
// lists; the others as they are); the keyframes of `free_ids` move, the
// others stay; the points whose first observing keyframe moved follow it.
// Returns the graph's figures (keyframes, edges, moved_keyframes = free ones);
// `corrected` when it was solved and applied.
LoopCorrectionReport FollowWeldingWindow(const std::unordered_map<frame_t, Rigid3d>& before,
                                         const std::vector<frame_t>& free_ids,
                                         const LoopCorrectionOptions& options,
                                         MapEditor* editor);

}  // namespace slamdb
