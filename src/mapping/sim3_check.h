// A check and refinement of a recognition's Sim(3) by projection (ORB-SLAM3's
// DetectCommonRegionsFromBoW after its Sim3Solver): the Sim(3) estimated from
// two keyframes' matched points is only as good as those few points, and a
// map that has just begun can give a wrong or imprecise scale (its points are
// poorly triangulated, and the reprojection in two nearby views hardly
// constrains the scale). So the candidate's window (the candidate and its
// best covisible keyframes) is projected with the Sim(3):
//
//  1. coarsely (a wide radius) into the recognizing keyframe, which must
//     match enough of the window's points (ORB-SLAM3: 50 at 8 pixels), and
//     into the keyframe's covisible neighbours through their poses in their
//     own map;
//  2. the Sim(3) is refined on all those matches (estimators/sim3.h,
//     RefineSim3InViews): the neighbours' baselines make its scale
//     observable;
//  3. finely with the refined Sim(3) into the keyframe (ORB-SLAM3: 80 at 5
//     pixels) and into its neighbours, a few of which must see the window
//     too (ORB-SLAM3: 3 keyframes of 30 matches at 3 pixels). The baseline
//     between those keyframes, in the recognizing map's units, times the
//     Sim(3)'s scale must match the candidate map's, so a wrong scale fails
//     here.
//
// Thread safety: none needed (reads the maps). Deterministic.
#pragma once

#include <vector>

#include "geometry/rigid3.h"
#include "mapping/mapping_context.h"
#include "scene/map.h"

namespace slamdb {

struct Sim3CheckOptions {
  // The candidate and this many of its best covisible keyframes give the
  // points projected (ORB-SLAM3: 10).
  int window_keyframes = 10;
  // The recognizing keyframe's best covisible keyframes projected into (at
  // most this many; ORB-SLAM3: 10).
  int neighbors_tried = 10;
  // Step 1: search radius in pixels at the predicted octave, largest
  // descriptor distance, and the matches the keyframe needs (ORB-SLAM3: 8,
  // 75, 50).
  double coarse_radius = 8.0;
  int coarse_max_distance = 75;
  int min_coarse_matches = 50;
  // Step 2: iterations of the refinement, Huber threshold (chi2, 2 DoF).
  int refine_iterations = 10;
  double refine_huber_chi2 = 5.991;
  // Rounds of matching and refinement: the first on the coarse matches,
  // each further one on the matches at step 3's radius in every view.
  int refine_rounds = 1;
  // Step 3: the keyframe (ORB-SLAM3: 5 pixels, distance 50, 80 matches) and
  // its neighbours (3 pixels, distance 75, 30 matches, 3 keyframes).
  double radius = 5.0;
  int max_distance = 50;
  int min_matches = 80;
  double neighbor_radius = 3.0;
  int neighbor_max_distance = 75;
  int min_neighbor_matches = 30;
  int confirming_neighbors = 3;
  // A point is projected only within these bounds of its distance range and
  // viewing angle (ORB-SLAM's isInFrustum: 60 degrees).
  double min_distance_slack = 0.8;
  double max_distance_slack = 1.2;
  double min_view_cos = 0.5;

  bool Check() const;
};

struct Sim3CheckResult {
  int window_points = 0;
  int coarse_matches = 0;        // Step 1, the keyframe.
  int matches = 0;               // Step 3, the keyframe.
  int neighbors_tried = 0;       // Step 3.
  int confirming_neighbors = 0;
  bool passed = false;
  // The refined Sim(3) (x_keyframe_camera = S * x_candidate_world), set
  // once step 2 ran.
  Sim3d cam_from_candidate_world;
};

// `cam_from_candidate_world`: x_keyframe_camera = S * x_candidate_world (the
// recognition's Sim(3) composed with the candidate's pose). `map` holds
// keyframe_id, `candidate_map` candidate_id (another map: a merge).
Sim3CheckResult CheckSim3ByProjection(const Map& map, frame_t keyframe_id,
                                      const Map& candidate_map, frame_t candidate_id,
                                      const Sim3d& cam_from_candidate_world,
                                      const MappingContext& context,
                                      const Sim3CheckOptions& options);

// A point of a window matched to a keypoint.
struct ProjectionMatch {
  int point = -1;     // Index into the points searched.
  int keypoint = -1;  // Keypoint index in the keyframe.
};

// The `points` (positions in the world S maps from) that project into `kf`
// under `cam_from_world` and match a keypoint there, each keypoint at most
// once. `grid` is built over kf's keypoints.
std::vector<ProjectionMatch> MatchByProjection(const std::vector<const MapPoint*>& points,
                                               const Keyframe& kf, const KeypointGrid& grid,
                                               const Sim3d& cam_from_world, double radius,
                                               int max_distance, const MappingContext& context,
                                               const Sim3CheckOptions& options);

}  // namespace slamdb
