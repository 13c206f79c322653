// The frame being tracked: its features, a search grid over them, the pose
// estimate and, per keypoint, the map point it is matched to. Every tracking
// stage (motion model, reference keyframe, local map, relocalization) works
// on one of these, and the tracker keeps the last one as "the last frame".
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "estimators/bundle_adjustment.h"
#include "features/keypoint_grid.h"
#include "geometry/rigid3.h"
#include "scene/frame_record.h"
#include "scene/map.h"
#include "scene/map_proposal.h"
#include "estimators/projection.h"

namespace slamdb {

struct TrackedFrame {
  frame_t id = kInvalidFrameId;
  double timestamp = 0;
  std::shared_ptr<const FrameFeatures> features;
  KeypointGrid grid;
  Rigid3d cam_from_world;
  // Per keypoint: the matched map point or kInvalidPoint3dId.
  std::vector<point3d_t> point_ids;

  // A frame with no matches at the identity pose. Precondition:
  // frame.features is not null (CheckError otherwise).
  static TrackedFrame FromFrame(const Frame& frame);

  int NumKeypoints() const { return static_cast<int>(point_ids.size()); }
  const Keypoint& keypoint(int i) const { return features->keypoints[i]; }
  int NumMatches() const;
  // Matched point ids in keypoint order (a point appears once per keypoint
  // matched to it).
  std::vector<point3d_t> MatchedPointIds() const;
  // true where a keypoint has no match yet.
  std::vector<bool> FreeKeypoints() const;
  void ClearMatches();
  // Unmatches keypoints whose points are not (any more) in `map`.
  void DropMissingPoints(const Map& map);
};

// Refines frame->cam_from_world on the frame's matches against the fixed
// points of `map` (OptimizePoseMotionOnly; options.scale_factor is replaced
// by the camera's). Matches to points missing from the map are dropped first.
// On success the pose is updated, outlier matches are removed and the
// number of inliers is returned; on failure the pose and matches are left as
// they were and 0 is returned.
int RefineFramePose(const Map& map, const TrackingCamera& camera,
                    const PoseOptimizationOptions& options,
                    TrackedFrame* frame);

// The frame's 2D-3D matches, in keypoint order.
std::vector<PointMatch> PointMatchesOf(const TrackedFrame& frame);

// Keypoint pairs (frame keypoint, keyframe keypoint) of the points the frame
// and the keyframe both observe, in frame keypoint order.
FrameMatches MatchesThroughPoints(const TrackedFrame& frame,
                                  const Keyframe& keyframe,
                                  const std::string& kind);

}  // namespace slamdb
