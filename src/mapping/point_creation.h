// ORB-SLAM's LocalMapping::CreateNewMapPoints (monocular): new map points
// triangulated between a new keyframe and its best covisible keyframes from
// keypoint pairs found by SearchForTriangulation.
//
// Thread safety: none (mutates the map through the editor).
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "mapping/map_editor.h"
#include "mapping/mapping_context.h"
#include "mapping/triangulation_search.h"
#include "scene/map_proposal.h"

namespace slamdb {

struct PointCreationOptions {
  // Covisible keyframes paired with the new one (ORB-SLAM monocular: 20).
  int num_neighbors = 20;
  // Besides those, the keyframes nearest to the new one in frame id (its
  // predecessors when tracking forward, a recovered gap's two sides), up to
  // this many, each once. When the view turns over to new ground, as on a
  // drive past a moving object, the covisible keyframes share few keypoints
  // with the new one while the last few keyframes share the most (ORB-SLAM3
  // adds the previous keyframes in inertial mode only). 0: covisible only.
  // 3: with the local BA's second fixed keyframe, kitti00_200 with
  // object:110:30:0.35 stays in one map (docs/robustness.md).
  int num_temporal_neighbors = 3;
  // Keyframes with fewer keypoints than this (both the new one and the
  // neighbour) get no temporal neighbours: a degraded view (occluded, dark)
  // shares little with its covisible keyframes for a reason, and pairing two
  // of them in a row triangulated the occluder's edges (vamr_desk,
  // occlusion:294:60:0.8). 0: no such test; slamdb_run sets 0.9 x the
  // extractor's budget (as tracking.keyframe_min_keypoint_share).
  int temporal_min_keypoints = 0;
  // Pairs whose baseline / median scene depth of the neighbour is below this
  // are skipped (too little parallax to triangulate). ORB-SLAM's 0.01 gives
  // the median-depth point half the parallax gate below (0.57 degrees), so
  // such a pair can only make points nearer than the scene, the wrong ones
  // first where the camera turns past a moving object; 0.02 is the gate's
  // own tan(1.15 deg). On vamr_desk alone it cut the map's depth-scale
  // drift from 23.7x to 2.5x, with KeyframeDecisionOptions'
  // min_baseline_depth_ratio to 1.33x (docs/robustness.md).
  double min_baseline_depth_ratio = 0.02;
  // Rays whose parallax cosine is not below this are not triangulated
  // (ORB-SLAM: 0.9998, about 1.15 degrees).
  double max_parallax_cos = 0.9998;
  // Reprojection test in both views: squared pixel error below
  // reprojection_chi2 * sigma^2 of the keypoint's octave (2 DOF, 95%).
  double reprojection_chi2 = 5.991;
  // Scale consistency: the ratio of the distances to the two centers must
  // agree with the ratio of the octave scales within a factor of
  // scale_consistency_factor * scale_factor (ORB-SLAM's ratioFactor 1.5).
  double scale_consistency_factor = 1.5;
  // A new point nearer to either keyframe than this share of that
  // keyframe's median scene depth (the new keyframe's before its new points)
  // is dropped; 0: no such test (ORB-SLAM has none). On vamr_desk, where a
  // hand moves the checkerboard over the desk from frame 390 while the camera
  // barely moves, the board's moving features triangulate close to the
  // camera, tracking follows those points, and the map shrank 24x (median
  // depth of the matched points over their true depth, per 100 frames,
  // tools/plane_depth_scale.py); 0.3: 2.4x. kitti00_200 --sequential ATE
  // 1.052 -> 1.070 m, threaded within run-to-run noise (1.05-1.30 m). 0.5
  // keeps the map at 2.1x but its local BAs in the moving-board frames then
  // pull the early keyframes 4-6 cm off (vamr_desk frames 0-389 ATE 10 mm
  // instead of 3 mm). Off by default until the robustness matrix has
  // measured it: with 0.3 two tests with tight margins moved (a resumed
  // vamr_desk prefix's ATE 8% above the uninterrupted run's, bound 5%; one
  // borderline COLMAP verdict on an 80-frame prefix flipped).
  double min_depth_share = 0.0;
  TriangulationSearchOptions search;

  bool Check() const;
};

// Triangulates keypoint idx1 of kf1 with idx2 of kf2 (DLT) and applies
// ORB-SLAM's tests: parallax, positive depth in both, reprojection in both,
// scale consistency. Returns the world point, or nullopt when a test fails.
std::optional<Eigen::Vector3d> TriangulateKeypointPair(
    const Keyframe& kf1, int idx1, const Keyframe& kf2, int idx2,
    const MappingContext& context, const PointCreationOptions& options);

// The keyframes CreateNewMapPoints pairs with `keyframe_id`: its best
// `num_neighbors` covisible ones in covisibility order, then up to
// `num_temporal_neighbors` more, those nearest in frame id first (the earlier
// on a tie), none twice and never `keyframe_id` itself.
std::vector<frame_t> TriangulationNeighbors(const Map& map, frame_t keyframe_id,
                                            const MappingContext& context,
                                            const PointCreationOptions& options);

// Creates the new points of keyframe `keyframe_id`: for each of its
// TriangulationNeighbors (in order), SearchForTriangulation, then
// TriangulateKeypointPair for each pair. A new point gets an id from `ids`,
// observations in both keyframes, origin kRecovery if the new keyframe comes
// from recovery (else kTracking), first_keyframe = keyframe_id, and its
// descriptor, normal and depth range. Returns the new point ids in creation
// order. Throws CheckError if !options.Check().
std::vector<point3d_t> CreateNewMapPoints(frame_t keyframe_id,
                                          const MappingContext& context,
                                          const PointCreationOptions& options,
                                          IdSource* ids, MapEditor* editor);

}  // namespace slamdb
