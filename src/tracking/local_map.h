// ORB-SLAM's TrackLocalMap: the local keyframes (those observing the frame's
// matched points, plus their best covisible neighbours), their points
// projected into the frame with the visibility test and searched around
// their predictions, then a motion-only pose optimization on all matches.
//
// Pure functions over an immutable map; deterministic.
#pragma once

#include <vector>

#include "estimators/bundle_adjustment.h"
#include "features/matcher.h"
#include "scene/map.h"
#include "tracking/frame_tracking.h"
#include "estimators/projection.h"
#include "tracking/tracked_frame.h"

namespace slamdb {

struct LocalMapOptions {
  // At most this many local keyframes (ORB-SLAM: 80).
  int max_keyframes = 80;
  // For each of the `max_extended_keyframes` keyframes sharing most matched
  // points, up to `neighbors_added` of its `covisible_candidates` best
  // covisible keyframes (sharing at least min_covisible_shared points) join
  // the local map. ORB-SLAM extends every first-level keyframe from its
  // precomputed covisibility graph; here covisibility is counted on demand,
  // so only the strongest are extended (the cost must not grow with the map).
  int max_extended_keyframes = 20;
  int covisible_candidates = 10;
  int neighbors_added = 2;
  int min_covisible_shared = 15;
  VisibilityOptions visibility;
  // Search radius (pixels at octave 0) by viewing angle: ORB-SLAM's
  // RadiusByViewingCos, narrow_radius_px when cos > narrow_view_cos, else
  // wide_radius_px; multiplied by the caller's radius factor.
  double narrow_view_cos = 0.998;
  double narrow_radius_px = 2.5;
  double wide_radius_px = 4.0;
  // Candidate octaves: [predicted - 1, predicted] (ORB-SLAM).
  int octaves_below = 1;
  int octaves_above = 0;
  double nn_ratio = 0.8;
  int max_distance = kThHigh;

  bool Check() const;
};

// The local map of a frame.
struct LocalMap {
  // Local keyframes, those sharing most matched points first.
  std::vector<frame_t> keyframes;
  // Points of the local keyframes, ascending ids.
  std::vector<point3d_t> points;
  // The keyframe sharing most matched points (ties to the higher id), or
  // kInvalidFrameId when no matched point is in the map.
  frame_t best_keyframe = kInvalidFrameId;
};

// ORB-SLAM's UpdateLocalKeyFrames + UpdateLocalPoints for a frame matched to
// `matched_points` (ids missing from the map are ignored).
LocalMap BuildLocalMap(const Map& map,
                       const std::vector<point3d_t>& matched_points,
                       const LocalMapOptions& options);

// ORB-SLAM's SearchLocalPoints: projects the local points the frame has not
// matched yet under frame->cam_from_world and matches the visible ones to
// free keypoints. Adds the matches to the frame; appends the visible points
// (matched or not) to `visible` when given. Returns the number of new
// matches.
int SearchLocalPoints(const Map& map, const LocalMap& local_map,
                      const TrackingCamera& camera,
                      const LocalMapOptions& options, double radius_factor,
                      TrackedFrame* frame,
                      std::vector<point3d_t>* visible = nullptr);

struct LocalMapTrackingResult {
  StageResult stage;
  LocalMap local_map;
  // Points that were in the frame's view: its matches before the search and
  // the local points passing the visibility test (ascending, unique).
  std::vector<point3d_t> visible;
  // Wall time of the three steps (ms).
  double build_ms = 0;
  double search_ms = 0;
  double pose_ms = 0;
};

// BuildLocalMap around the frame's matches, SearchLocalPoints with
// `radius_factor` (1 normally, larger right after a relocalization), and a
// pose refinement on all matches; success with at least `min_inliers`.
LocalMapTrackingResult TrackLocalMap(const Map& map,
                                     const TrackingCamera& camera,
                                     const LocalMapOptions& options,
                                     const PoseOptimizationOptions& pose_options,
                                     double radius_factor, int min_inliers,
                                     TrackedFrame* frame);

// Tracking from a predicted pose alone, for a frame whose frame-to-frame
// stages (motion model, reference keyframe) or local-map tracking fell short:
// clears the frame's matches, builds the local map around `seed_points` (the
// last frame's and the reference keyframe's points), searches it with
// `wide_radius_factor` around frame->cam_from_world, refines the pose, then
// searches again with factor 1 around the refined pose and refines. Success
// with at least `min_inliers`; on failure the frame's matches are cleared.
LocalMapTrackingResult TrackLocalMapFromPose(
    const Map& map, const std::vector<point3d_t>& seed_points,
    const TrackingCamera& camera, const LocalMapOptions& options,
    const PoseOptimizationOptions& pose_options, double wide_radius_factor,
    int min_inliers, TrackedFrame* frame);

}  // namespace slamdb
