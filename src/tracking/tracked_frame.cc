#include "tracking/tracked_frame.h"

#include <unordered_map>

#include "util/check.h"

namespace slamdb {

TrackedFrame TrackedFrame::FromFrame(const Frame& frame) {
  THROW_CHECK(frame.features != nullptr);
  TrackedFrame tracked;
  tracked.id = frame.id;
  tracked.timestamp = frame.timestamp;
  tracked.features = frame.features;
  tracked.grid = KeypointGrid(frame.features->keypoints);
  tracked.point_ids.assign(frame.features->size(), kInvalidPoint3dId);
  return tracked;
}

int TrackedFrame::NumMatches() const {
  int n = 0;
  for (point3d_t id : point_ids) n += id != kInvalidPoint3dId;
  return n;
}

std::vector<point3d_t> TrackedFrame::MatchedPointIds() const {
  std::vector<point3d_t> ids;
  for (point3d_t id : point_ids) {
    if (id != kInvalidPoint3dId) ids.push_back(id);
  }
  return ids;
}

std::vector<bool> TrackedFrame::FreeKeypoints() const {
  std::vector<bool> free(point_ids.size());
  for (size_t i = 0; i < point_ids.size(); ++i) {
    free[i] = point_ids[i] == kInvalidPoint3dId;
  }
  return free;
}

void TrackedFrame::ClearMatches() {
  point_ids.assign(point_ids.size(), kInvalidPoint3dId);
}

void TrackedFrame::DropMissingPoints(const Map& map) {
  for (point3d_t& id : point_ids) {
    if (id != kInvalidPoint3dId && !map.HasPoint(id)) id = kInvalidPoint3dId;
  }
}

int RefineFramePose(const Map& map, const TrackingCamera& camera,
                    const PoseOptimizationOptions& options,
                    TrackedFrame* frame) {
  frame->DropMissingPoints(map);
  std::vector<PoseObservation> observations;
  std::vector<int> keypoint_of;
  for (int i = 0; i < frame->NumKeypoints(); ++i) {
    const point3d_t id = frame->point_ids[i];
    if (id == kInvalidPoint3dId) continue;
    const Keypoint& kp = frame->keypoint(i);
    observations.push_back(
        {Eigen::Vector2d(kp.u, kp.v), map.point(id).position, kp.octave});
    keypoint_of.push_back(i);
  }
  PoseOptimizationOptions opts = options;
  opts.scale_factor = camera.ScaleFactor();
  if (static_cast<int>(observations.size()) < opts.min_inliers) return 0;
  const PoseOptimizationResult result = OptimizePoseMotionOnly(
      observations, camera.K(), frame->cam_from_world, opts);
  if (!result.success) return 0;
  frame->cam_from_world = result.cam_from_world;
  for (size_t k = 0; k < keypoint_of.size(); ++k) {
    if (!result.inlier_mask[k]) {
      frame->point_ids[keypoint_of[k]] = kInvalidPoint3dId;
    }
  }
  return result.num_inliers;
}

std::vector<PointMatch> PointMatchesOf(const TrackedFrame& frame) {
  std::vector<PointMatch> matches;
  for (int i = 0; i < frame.NumKeypoints(); ++i) {
    if (frame.point_ids[i] != kInvalidPoint3dId) {
      matches.push_back({i, frame.point_ids[i]});
    }
  }
  return matches;
}

FrameMatches MatchesThroughPoints(const TrackedFrame& frame,
                                  const Keyframe& keyframe,
                                  const std::string& kind) {
  FrameMatches matches;
  matches.other_frame_id = keyframe.frame_id;
  matches.kind = kind;
  std::unordered_map<point3d_t, int32_t> keypoint_of_point;
  for (size_t j = 0; j < keyframe.point_ids.size(); ++j) {
    if (keyframe.point_ids[j] != kInvalidPoint3dId) {
      keypoint_of_point.emplace(keyframe.point_ids[j], static_cast<int32_t>(j));
    }
  }
  for (int i = 0; i < frame.NumKeypoints(); ++i) {
    const point3d_t id = frame.point_ids[i];
    if (id == kInvalidPoint3dId) continue;
    auto it = keypoint_of_point.find(id);
    if (it != keypoint_of_point.end()) matches.pairs.emplace_back(i, it->second);
  }
  return matches;
}

}  // namespace slamdb
