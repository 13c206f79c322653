// Monocular map initialization (ORB-SLAM's MonocularInitialization and
// CreateInitialMapMonocular): a reference frame is held; each later frame is
// matched to it (SearchForInitialization) and, with enough matches, handed
// to the two-view initializer (estimators/two_view.h). A successful
// reconstruction becomes an initial map: two keyframes (the reference at the
// identity), the triangulated points, a two-view bundle adjustment with the
// reference fixed, and a scale that puts the median depth in the reference
// at 1.
//
// Thread safety: none. Deterministic for fixed inputs and options.
#pragma once

#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "estimators/bundle_adjustment.h"
#include "estimators/two_view.h"
#include "features/matcher.h"
#include "scene/frame_record.h"
#include "scene/map_proposal.h"
#include "estimators/projection.h"

namespace slamdb {

struct InitializerOptions {
  // A reference frame needs more keypoints than this; a frame with fewer is
  // not tried (ORB-SLAM: 100).
  int min_features = 100;
  // Fewer matches to the reference than this make the frame the new
  // reference (ORB-SLAM: 100).
  int min_matches = 100;
  // So do matches of which fewer than this are inliers of the homography and
  // fewer of the fundamental matrix (a failed two-view attempt): the
  // matcher's windows follow the earlier matches, so a reference seen from
  // far off keeps hundreds of matches that are mostly wrong, and it would
  // be kept for good (vamr_desk after 1.5 s of darkness: ~400 matches with
  // 60-130 inliers, and no new map in the 390 frames left).
  int min_model_inliers = 100;
  // ORB-SLAM's matcher(0.9, true) with a 100 px window, over every octave:
  // ORB-SLAM matches octave 0 only, but of an initialization extractor with
  // 2x (ORB-SLAM2) or 5x (ORB-SLAM3) the features; with the tracking
  // extractor's features octave 0 alone gives too few matches (vamr_desk:
  // ~150 instead of ~500, and a map 200 frames later).
  InitializationMatchOptions matching = [] {
    InitializationMatchOptions o;
    o.max_octave = -1;
    return o;
  }();
  // A frame whose matches moved less than this many pixels (90th
  // percentile) is standby: no_parallax without a two-view attempt. 2 px is
  // a quarter of what the two-view's 1 degree of parallax needs at f = 450,
  // and the shortcut saves its RANSACs on every frame of a camera at rest.
  double standby_disparity_px = 2.0;
  TwoViewOptions two_view;
  // The two-view bundle adjustment (ORB-SLAM: 20 iterations).
  BundleAdjustmentOptions bundle_adjustment = [] {
    BundleAdjustmentOptions o;
    o.max_iterations = 20;
    return o;
  }();
  // Points left after the bundle adjustment needed for a map (ORB-SLAM2:
  // 100).
  int min_points = 100;

  bool Check() const;
};

// Two views and their matches as the two-view initializer reconstructed
// them; the input of BuildInitialMap.
struct TwoViewReconstruction {
  frame_t reference_id = kInvalidFrameId;
  double reference_timestamp = 0;
  std::shared_ptr<const FrameFeatures> reference;
  frame_t current_id = kInvalidFrameId;
  double current_timestamp = 0;
  std::shared_ptr<const FrameFeatures> current;
  // The current camera; the reference is at the identity.
  Rigid3d cam_from_world;
  // (reference keypoint, current keypoint) and its triangulated point in
  // the reference frame, for the triangulated matches only.
  std::vector<std::pair<int, int>> matches;
  std::vector<Eigen::Vector3d> points;
};

// The initial map of a reconstruction: bundle adjusted (reference fixed),
// points with an outlier observation dropped, scaled to median depth 1 in
// the reference, descriptors, normals and depth ranges computed. Ids come
// from `ids` (the map id and then one per point, in match order), drawn
// only on success. nullopt when fewer than options.min_points points
// survive or the median depth is not positive.
std::optional<Map> BuildInitialMap(const TwoViewReconstruction& reconstruction,
                                   const TrackingCamera& camera,
                                   const InitializerOptions& options,
                                   IdSource* ids);

// What one frame did to the initializer.
struct InitializationAttempt {
  bool success = false;
  // Why the frame has no pose: kNotInitialized (became the reference, or the
  // reconstruction was rejected), kTooFewFeatures, kTooFewMatches or
  // kNoParallax.
  FailureReason reason = FailureReason::kNotInitialized;
  // The frame's matches to the reference (kind "reference"); no pairs and
  // other_frame_id kInvalidFrameId when no reference was there to match.
  FrameMatches reference_matches;
  // Diagnostics of the two-view attempt, when there was one.
  std::optional<TwoViewResult> two_view;

  // On success: the map (two keyframes, the reference and this frame), this
  // frame's pose in it and, per keypoint of this frame, its map point.
  std::optional<Map> map;
  frame_t reference_frame_id = kInvalidFrameId;
  Rigid3d cam_from_world;
  std::vector<point3d_t> point_ids;
};

class MonocularInitializer {
 public:
  // `camera` must outlive the initializer.
  MonocularInitializer(const InitializerOptions& options,
                       const TrackingCamera* camera);

  // Drops the reference frame.
  void Reset();
  // Makes `frame` the reference when it has more than min_features
  // keypoints (returns whether it did). Precondition: frame.features.
  bool SetReference(const Frame& frame);
  bool HasReference() const { return reference_.features != nullptr; }
  frame_t ReferenceId() const { return reference_.id; }

  // One frame: becomes the reference, or is matched to it and tried. On
  // success the reference is dropped (the caller owns the new map) and ids
  // were drawn from `ids`. Precondition: frame.features is not null.
  InitializationAttempt Process(const Frame& frame, IdSource* ids);

 private:
  InitializerOptions options_;
  const TrackingCamera* camera_;
  Frame reference_;
  // Where each reference keypoint was last matched (ORB-SLAM's
  // mvbPrevMatched): the centers of the next search windows.
  std::vector<Eigen::Vector2d> window_centers_;
};

}  // namespace slamdb
