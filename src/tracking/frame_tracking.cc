#include "tracking/frame_tracking.h"

#include <cmath>
#include <unordered_set>

#include <Eigen/Geometry>

#include "util/check.h"

namespace slamdb {
namespace {

// Writes the matches of a projection search into the frame.
void AssignMatches(const std::vector<point3d_t>& point_ids,
                   const std::vector<int>& point_to_keypoint,
                   TrackedFrame* frame) {
  for (size_t p = 0; p < point_ids.size(); ++p) {
    if (point_to_keypoint[p] >= 0) {
      frame->point_ids[point_to_keypoint[p]] = point_ids[p];
    }
  }
}

// Refines the pose on the frame's matches and judges the stage.
StageResult FinishStage(const Map& map, const TrackingCamera& camera,
                        const PoseOptimizationOptions& pose_options,
                        int num_matches, int min_inliers, TrackedFrame* frame) {
  StageResult result;
  result.num_matches = num_matches;
  result.num_inliers = RefineFramePose(map, camera, pose_options, frame);
  result.success = result.num_inliers >= min_inliers;
  result.reason = result.success ? FailureReason::kNone
                                 : FailureReason::kTrackingFailed;
  return result;
}

}  // namespace

bool MotionModelOptions::Check() const {
  return radius_px > 0 && retry_radius_px >= radius_px && min_matches >= 0 &&
         octave_range >= 0 && max_distance >= 0 && min_inliers >= 0;
}

bool ReferenceKeyframeOptions::Check() const {
  return nn_ratio > 0 && nn_ratio <= 1 && max_distance >= 0 &&
         min_matches >= 0 && min_inliers >= 0;
}

StageResult TrackWithMotionModel(const Map& map, const TrackedFrame& last_frame,
                                 const TrackingCamera& camera,
                                 const MotionModelOptions& options,
                                 const PoseOptimizationOptions& pose_options,
                                 TrackedFrame* frame) {
  THROW_CHECK(options.Check());
  frame->ClearMatches();
  // The last frame's points as predicted in this frame.
  std::vector<ProjectedPoint> projected;
  std::vector<point3d_t> projected_ids;
  std::unordered_set<point3d_t> seen;
  for (int i = 0; i < last_frame.NumKeypoints(); ++i) {
    const point3d_t id = last_frame.point_ids[i];
    if (id == kInvalidPoint3dId || !map.HasPoint(id) || !seen.insert(id).second) {
      continue;
    }
    const MapPoint& point = map.point(id);
    Eigen::Vector2d uv;
    double depth;
    if (!camera.Project(frame->cam_from_world, point.position, &uv, &depth) ||
        !camera.InImage(uv.x(), uv.y())) {
      continue;
    }
    const Keypoint& kp = last_frame.keypoint(i);
    ProjectedPoint p;
    p.u = uv.x();
    p.v = uv.y();
    p.octave = kp.octave;
    p.angle_deg = kp.angle_deg;
    p.descriptor = point.descriptor;
    projected.push_back(p);
    projected_ids.push_back(id);
  }

  ProjectionMatchOptions matching;
  matching.scale_factor = camera.ScaleFactor();
  matching.octaves_below = options.octave_range;
  matching.octaves_above = options.octave_range;
  matching.nn_ratio = 1.0;  // ORB-SLAM has no ratio test here.
  matching.max_distance = options.max_distance;
  matching.check_orientation = options.check_orientation;
  std::vector<int> point_to_keypoint;
  matching.radius_factor = options.radius_px;
  int num_matches = SearchByProjection(projected, frame->features->keypoints,
                                       frame->features->descriptors,
                                       frame->grid, matching, &point_to_keypoint);
  if (num_matches < options.min_matches) {
    matching.radius_factor = options.retry_radius_px;
    num_matches = SearchByProjection(projected, frame->features->keypoints,
                                     frame->features->descriptors, frame->grid,
                                     matching, &point_to_keypoint);
  }
  if (num_matches < options.min_matches) {
    StageResult result;
    result.reason = FailureReason::kTooFewMatches;
    result.num_matches = num_matches;
    return result;
  }
  AssignMatches(projected_ids, point_to_keypoint, frame);
  return FinishStage(map, camera, pose_options, num_matches,
                     options.min_inliers, frame);
}

StageResult TrackReferenceKeyframe(const Map& map, const Keyframe& keyframe,
                                   const TrackingCamera& camera,
                                   const ReferenceKeyframeOptions& options,
                                   const PoseOptimizationOptions& pose_options,
                                   TrackedFrame* frame) {
  THROW_CHECK(options.Check());
  frame->ClearMatches();
  std::vector<int> keyframe_keypoints;
  std::vector<uint8_t> descriptors;
  for (size_t j = 0; j < keyframe.point_ids.size(); ++j) {
    const point3d_t id = keyframe.point_ids[j];
    if (id == kInvalidPoint3dId || !map.HasPoint(id)) continue;
    keyframe_keypoints.push_back(static_cast<int>(j));
    const uint8_t* d = keyframe.DescriptorOf(static_cast<int>(j));
    descriptors.insert(descriptors.end(), d, d + kDescriptorBytes);
  }
  DescriptorMatchOptions matching;
  matching.nn_ratio = options.nn_ratio;
  matching.max_distance = options.max_distance;
  matching.mutual = true;
  const std::vector<DescriptorMatch> matches =
      MatchDescriptors(frame->features->descriptors, descriptors, matching);

  std::vector<bool> keep(matches.size(), true);
  if (options.check_orientation) {
    std::vector<float> rotation;
    rotation.reserve(matches.size());
    for (const DescriptorMatch& m : matches) {
      rotation.push_back(
          keyframe.keypoints()[keyframe_keypoints[m.index_b]].angle_deg -
          frame->keypoint(m.index_a).angle_deg);
    }
    keep = RotationConsistencyMask(rotation);
  }
  std::unordered_set<point3d_t> used;
  int num_matches = 0;
  for (size_t k = 0; k < matches.size(); ++k) {
    if (!keep[k]) continue;
    const point3d_t id = keyframe.point_ids[keyframe_keypoints[matches[k].index_b]];
    if (!used.insert(id).second) continue;
    frame->point_ids[matches[k].index_a] = id;
    ++num_matches;
  }
  if (num_matches < options.min_matches) {
    frame->ClearMatches();
    StageResult result;
    result.reason = FailureReason::kTooFewMatches;
    result.num_matches = num_matches;
    return result;
  }
  return FinishStage(map, camera, pose_options, num_matches,
                     options.min_inliers, frame);
}

Rigid3d ScaleMotion(const Rigid3d& motion, double factor) {
  if (factor == 1.0) return motion;
  // exp(factor * log(motion)) on SE(3): the rotation vector w and the
  // translation's twist part u = V(w)^-1 t scale linearly.
  const Eigen::AngleAxisd aa(motion.rotation);
  const Eigen::Vector3d w = aa.angle() * aa.axis();
  const auto v_matrix = [](const Eigen::Vector3d& omega) {
    const double theta = omega.norm();
    Eigen::Matrix3d W;
    W << 0, -omega.z(), omega.y(), omega.z(), 0, -omega.x(), -omega.y(),
        omega.x(), 0;
    if (theta < 1e-9) return Eigen::Matrix3d(Eigen::Matrix3d::Identity() + 0.5 * W);
    const double a = (1 - std::cos(theta)) / (theta * theta);
    const double b = (theta - std::sin(theta)) / (theta * theta * theta);
    return Eigen::Matrix3d(Eigen::Matrix3d::Identity() + a * W + b * W * W);
  };
  const Eigen::Vector3d u = v_matrix(w).inverse() * motion.translation;
  const Eigen::Vector3d w_scaled = factor * w;
  const double angle = w_scaled.norm();
  const Eigen::Quaterniond rotation =
      angle < 1e-12 ? Eigen::Quaterniond::Identity()
                    : Eigen::Quaterniond(Eigen::AngleAxisd(angle, w_scaled / angle));
  return Rigid3d(rotation, v_matrix(w_scaled) * (factor * u));
}

}  // namespace slamdb
