// Duplicate fusion (ORB-SLAM's ORBmatcher::Fuse and
// LocalMapping::SearchInNeighbors): map points are projected into keyframes
// that do not observe them; where a keypoint matches, the point gains that
// observation, or, if the keypoint already has a point, the two points are
// merged (the one with more observations survives).
//
// Thread safety: none (mutates the map through the editor).
#pragma once

#include <vector>

#include "features/matcher.h"
#include "mapping/map_editor.h"
#include "mapping/mapping_context.h"

namespace slamdb {

struct FusionOptions {
  // First neighbours of the new keyframe (ORB-SLAM monocular: 20) ...
  int num_neighbors = 20;
  // ... and, for each of them, this many of its own best covisible
  // keyframes (ORB-SLAM2: 5, ORB-SLAM3: 20).
  int num_second_neighbors = 5;
  // Search radius in pixels at the predicted octave's scale (ORB-SLAM: 3).
  double radius = 3.0;
  int max_distance = kThLow;
  // The keypoint must be within reprojection_chi2 * sigma^2 of the
  // projection (squared pixels, 2 DOF, 95%).
  double reprojection_chi2 = 5.991;
  // The point's distance must lie in
  // [min_distance_slack * min_distance, max_distance_slack * max_distance].
  double min_distance_slack = 0.8;
  double max_distance_slack = 1.2;
  // Cosine of the largest angle between the viewing ray and the point's
  // mean viewing direction (ORB-SLAM: 0.5, i.e. 60 degrees).
  double min_view_cos = 0.5;

  bool Check() const;
};

// Projects each of `point_ids` (those still in the map and not yet observed
// by the keyframe) into keyframe `keyframe_id` and fuses it with the best
// matching keypoint there. Returns the number of points fused (new
// observations plus merges). Throws CheckError if !options.Check().
int FuseIntoKeyframe(frame_t keyframe_id,
                     const std::vector<point3d_t>& point_ids,
                     const MappingContext& context,
                     const FusionOptions& options, KeypointGridCache* grids,
                     MapEditor* editor);

// SearchInNeighbors: fuses the points of keyframe `keyframe_id` into its
// first and second neighbours, then the neighbours' points into it, and
// refreshes the descriptor, normal and depth range of its points. Returns
// the number of fusions.
int SearchInNeighbors(frame_t keyframe_id, const MappingContext& context,
                      const FusionOptions& options, KeypointGridCache* grids,
                      MapEditor* editor);

}  // namespace slamdb
