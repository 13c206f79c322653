// Registers one stored, untracked frame against the map through a posed
// neighbour: the recovery worker's per-frame step (Dou et al., Sensors 2024,
// section 3.2). Works on the frame's stored keypoints and descriptors only.
//
//  1. The neighbour's map points are projected with the predicted pose and
//     searched in a window around it (ORB-SLAM's motion-model search, with
//     the descriptor acceptance threshold halved: kThLow instead of
//     kThHigh); a second search with twice the window if too few match.
//  2. PnP + RANSAC on those 2D-3D matches (the prediction competes as a
//     hypothesis), then motion-only pose optimization.
//  3. The points of the keyframes that share most points with it are
//     projected with that pose and searched (again with kThLow), and the
//     pose is optimized on every match; registered with at least
//     min_inliers inliers.
//
// Thread safety: pure function of its arguments.
#pragma once

#include <memory>
#include <unordered_map>
#include <vector>

#include "estimators/bundle_adjustment.h"
#include "estimators/pnp.h"
#include "estimators/projection.h"
#include "features/keypoint_grid.h"
#include "features/matcher.h"
#include "scene/frame_record.h"
#include "scene/map.h"

namespace slamdb {

struct FrameRegistrationOptions {
  // Step 1: search window (pixels at octave 0, times scale_factor^octave)
  // and descriptor acceptance.
  double neighbor_radius_px = 15;
  int neighbor_max_distance = kThLow;
  double nn_ratio = 0.9;
  bool check_orientation = true;
  // Fewer matches than this: search again with twice the window.
  int min_neighbor_matches = 20;
  // Step 2. PnP's own refinement is off: the motion-only optimization that
  // follows does it (with the octave weights), at a third of the cost.
  PnpOptions pnp = [] {
    PnpOptions o;
    o.max_reprojection_error_px = 4.0;
    o.min_inliers = 15;
    o.refine = false;
    return o;
  }();
  PoseOptimizationOptions pose;
  // Step 3: keyframes whose points are searched (most shared first), the
  // window (ORB-SLAM's local map search: 4 px, 2.5x... here one radius) and
  // the descriptor acceptance.
  int max_local_keyframes = 5;
  double local_radius_px = 4;
  int local_max_distance = kThLow;
  VisibilityOptions visibility;
  // A frame is registered with at least this many inliers (the forward
  // tracker's min_inliers).
  int min_inliers = 30;

  bool Check() const;
};

// Points of a recovery walk that are not in the map (their ids are not the
// map's): triangulated between recovered frames, for the frames before them.
// They have no observations.
using WalkPoints = std::unordered_map<point3d_t, MapPoint>;

// The posed frame a frame is registered against.
struct RegistrationNeighbor {
  frame_t frame_id = kInvalidFrameId;
  Rigid3d cam_from_world;
  std::shared_ptr<const FrameFeatures> features;
  // Its keypoints' points (in the map registered against, or walk points).
  std::vector<PointMatch> point_matches;
};

// The neighbour keyframe `id` of `map` makes (its pose, features and
// points).
RegistrationNeighbor NeighborFromKeyframe(const Map& map, frame_t id);

struct FrameRegistrationResult {
  bool success = false;
  FailureReason reason = FailureReason::kNone;  // When !success.
  Rigid3d cam_from_world;  // When success.
  // Inlier 2D-3D matches, ascending keypoint index.
  std::vector<PointMatch> point_matches;
  // The neighbour's keypoints matched (this frame's keypoint, its keypoint),
  // through the shared points.
  std::vector<std::pair<int32_t, int32_t>> neighbor_pairs;
  // The keyframe sharing most inlier points (kInvalidFrameId: none).
  frame_t best_keyframe = kInvalidFrameId;
  // Diagnostics: matches after step 1, PnP inliers, final inliers.
  int num_neighbor_matches = 0;
  int num_pnp_inliers = 0;
  int num_inliers = 0;
  // Wall time of the steps (ms): neighbour search, PnP + RANSAC, first pose
  // optimization, local points search, final optimization.
  double neighbor_search_ms = 0, pnp_ms = 0, pnp_refine_ms = 0,
         local_search_ms = 0, final_refine_ms = 0;
};

// Registers `features` (with its grid) against `map` through `neighbor`,
// starting from `predicted_cam_from_world`. The neighbour's matches may name
// points of `walk_points` (step 1 searches them as the map's; the result's
// point_matches may hold them). Throws CheckError if !options.Check().
FrameRegistrationResult RegisterFrame(const FrameFeatures& features,
                                      const KeypointGrid& grid, const Map& map,
                                      const RegistrationNeighbor& neighbor,
                                      const Rigid3d& predicted_cam_from_world,
                                      const TrackingCamera& camera,
                                      const FrameRegistrationOptions& options,
                                      const WalkPoints* walk_points = nullptr);

}  // namespace slamdb
