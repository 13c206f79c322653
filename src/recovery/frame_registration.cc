#include "recovery/frame_registration.h"

#include <algorithm>
#include <unordered_map>
#include <unordered_set>

#include "util/check.h"
#include "util/timer.h"

namespace slamdb {
namespace {

// Per keypoint of the frame being registered: the map point it matched.
using PointOfKeypoint = std::vector<point3d_t>;

// The map's points and the walk's.
class Points {
 public:
  Points(const Map& map, const WalkPoints* walk) : map_(map), walk_(walk) {}
  bool Has(point3d_t id) const {
    return map_.HasPoint(id) || (walk_ != nullptr && walk_->count(id) > 0);
  }
  const MapPoint& Get(point3d_t id) const {
    if (walk_ != nullptr) {
      auto it = walk_->find(id);
      if (it != walk_->end()) return it->second;
    }
    return map_.point(id);
  }

 private:
  const Map& map_;
  const WalkPoints* walk_;
};

// Optimizes `pose` on the frame's matches and drops the outliers from
// `matched`. Returns the inlier count (0 when the optimizer failed, with
// `matched` left alone).
int OptimizeOnMatches(const FrameFeatures& features, const Points& points,
                      const TrackingCamera& camera,
                      const PoseOptimizationOptions& options,
                      PointOfKeypoint* matched, Rigid3d* pose) {
  std::vector<PoseObservation> observations;
  std::vector<int> keypoint_of;
  for (size_t i = 0; i < matched->size(); ++i) {
    const point3d_t id = (*matched)[i];
    if (id == kInvalidPoint3dId) continue;
    const Keypoint& kp = features.keypoints[i];
    observations.push_back(
        {Eigen::Vector2d(kp.u, kp.v), points.Get(id).position, kp.octave});
    keypoint_of.push_back(static_cast<int>(i));
  }
  PoseOptimizationOptions opts = options;
  opts.scale_factor = camera.ScaleFactor();
  if (static_cast<int>(observations.size()) < opts.min_inliers) return 0;
  const PoseOptimizationResult result =
      OptimizePoseMotionOnly(observations, camera.K(), *pose, opts);
  if (!result.success) return 0;
  *pose = result.cam_from_world;
  for (size_t k = 0; k < keypoint_of.size(); ++k) {
    if (!result.inlier_mask[k]) (*matched)[keypoint_of[k]] = kInvalidPoint3dId;
  }
  return result.num_inliers;
}

// Searches `point_ids` (not matched yet) around their projections under
// `pose` and records the matches in `matched`. Returns how many.
int SearchPoints(const std::vector<point3d_t>& point_ids,
                 const std::vector<float>& angles, const Points& points,
                 const FrameFeatures& features, const KeypointGrid& grid,
                 const Rigid3d& pose, const TrackingCamera& camera,
                 const VisibilityOptions* visibility,
                 const ProjectionMatchOptions& matching,
                 PointOfKeypoint* matched) {
  const Eigen::Vector3d center = pose.Inverse().translation;
  std::vector<ProjectedPoint> projected;
  std::vector<point3d_t> projected_ids;
  for (size_t k = 0; k < point_ids.size(); ++k) {
    const MapPoint& point = points.Get(point_ids[k]);
    ProjectedPoint p;
    if (visibility != nullptr) {
      const std::optional<PointInView> view =
          ProjectIfVisible(point, pose, center, camera, *visibility);
      if (!view) continue;
      p.u = view->uv.x();
      p.v = view->uv.y();
      p.octave = view->octave;
    } else {
      Eigen::Vector2d uv;
      double depth = 0;
      if (!camera.Project(pose, point.position, &uv, &depth) ||
          !camera.InImage(uv.x(), uv.y())) {
        continue;
      }
      p.u = uv.x();
      p.v = uv.y();
      p.octave = camera.PredictOctave(point.max_distance,
                                      (point.position - center).norm());
    }
    p.angle_deg = angles.empty() ? -1.f : angles[k];
    p.descriptor = point.descriptor;
    projected.push_back(p);
    projected_ids.push_back(point_ids[k]);
  }
  if (projected.empty()) return 0;
  std::vector<bool> available(matched->size());
  for (size_t i = 0; i < matched->size(); ++i) {
    available[i] = (*matched)[i] == kInvalidPoint3dId;
  }
  std::vector<int> point_to_keypoint;
  const int n = SearchByProjection(projected, features.keypoints,
                                   features.descriptors, grid, matching,
                                   &point_to_keypoint, &available);
  for (size_t p = 0; p < projected.size(); ++p) {
    if (point_to_keypoint[p] >= 0) {
      (*matched)[point_to_keypoint[p]] = projected_ids[p];
    }
  }
  return n;
}


// Keyframes observing the matched points, most shared first (ties to the
// later keyframe), at most `max_count`.
std::vector<frame_t> SharingKeyframes(const Points& points,
                                      const PointOfKeypoint& matched,
                                      int max_count) {
  std::unordered_map<frame_t, int> shared;
  for (point3d_t id : matched) {
    if (id == kInvalidPoint3dId) continue;
    for (const auto& [kf, kp] : points.Get(id).observations) ++shared[kf];
  }
  std::vector<std::pair<frame_t, int>> ranked(shared.begin(), shared.end());
  std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second > b.second : a.first > b.first;
  });
  std::vector<frame_t> out;
  for (const auto& [kf, n] : ranked) {
    if (static_cast<int>(out.size()) >= max_count) break;
    out.push_back(kf);
  }
  return out;
}

}  // namespace

RegistrationNeighbor NeighborFromKeyframe(const Map& map, frame_t id) {
  const Keyframe& kf = map.keyframe(id);
  RegistrationNeighbor n;
  n.frame_id = id;
  n.cam_from_world = kf.cam_from_world;
  n.features = kf.features;
  for (size_t i = 0; i < kf.point_ids.size(); ++i) {
    if (kf.point_ids[i] != kInvalidPoint3dId) {
      n.point_matches.push_back({static_cast<int32_t>(i), kf.point_ids[i]});
    }
  }
  return n;
}

bool FrameRegistrationOptions::Check() const {
  return neighbor_radius_px > 0 && neighbor_max_distance >= 0 &&
         nn_ratio > 0 && nn_ratio <= 1 && min_neighbor_matches >= 0 &&
         pnp.Check() && pose.Check() && max_local_keyframes >= 0 &&
         local_radius_px > 0 && local_max_distance >= 0 &&
         visibility.Check() && min_inliers >= 0;
}

FrameRegistrationResult RegisterFrame(const FrameFeatures& features,
                                      const KeypointGrid& grid, const Map& map,
                                      const RegistrationNeighbor& neighbor,
                                      const Rigid3d& predicted_cam_from_world,
                                      const TrackingCamera& camera,
                                      const FrameRegistrationOptions& options,
                                      const WalkPoints* walk_points) {
  THROW_CHECK(options.Check());
  const Points points(map, walk_points);
  THROW_CHECK(neighbor.features != nullptr);
  FrameRegistrationResult result;
  result.reason = FailureReason::kTooFewMatches;
  const int num_keypoints = static_cast<int>(features.size());
  PointOfKeypoint matched(num_keypoints, kInvalidPoint3dId);

  // 1. The neighbour's points around the prediction.
  std::vector<point3d_t> neighbor_points;
  std::vector<float> neighbor_angles;
  std::unordered_map<point3d_t, int32_t> neighbor_keypoint_of;
  for (const PointMatch& m : neighbor.point_matches) {
    if (!points.Has(m.point_id) ||
        !neighbor_keypoint_of.emplace(m.point_id, m.keypoint_idx).second) {
      continue;
    }
    neighbor_points.push_back(m.point_id);
    neighbor_angles.push_back(
        neighbor.features->keypoints.at(m.keypoint_idx).angle_deg);
  }
  Timer timer;
  ProjectionMatchOptions matching;
  matching.scale_factor = camera.ScaleFactor();
  matching.radius_factor = options.neighbor_radius_px;
  matching.octaves_below = 1;
  matching.octaves_above = 1;
  matching.nn_ratio = options.nn_ratio;
  matching.max_distance = options.neighbor_max_distance;
  matching.check_orientation = options.check_orientation;
  int n = SearchPoints(neighbor_points, neighbor_angles, points, features, grid,
                       predicted_cam_from_world, camera, nullptr, matching,
                       &matched);
  if (n < options.min_neighbor_matches) {
    std::fill(matched.begin(), matched.end(), kInvalidPoint3dId);
    matching.radius_factor = 2 * options.neighbor_radius_px;
    n = SearchPoints(neighbor_points, neighbor_angles, points, features, grid,
                     predicted_cam_from_world, camera, nullptr, matching,
                     &matched);
  }
  result.num_neighbor_matches = n;
  result.neighbor_search_ms = timer.ElapsedMs();
  if (n < options.pnp.min_inliers) return result;
  timer.Restart();

  // 2. PnP + RANSAC, then the pose on its inliers.
  std::vector<Eigen::Vector2d> points2d;
  std::vector<Eigen::Vector3d> points3d;
  std::vector<int> keypoint_of;
  for (int i = 0; i < num_keypoints; ++i) {
    if (matched[i] == kInvalidPoint3dId) continue;
    points2d.emplace_back(features.keypoints[i].u, features.keypoints[i].v);
    points3d.push_back(points.Get(matched[i]).position);
    keypoint_of.push_back(i);
  }
  const PnpResult pnp = EstimatePosePnpRansac(
      points2d, points3d, camera.K(), options.pnp, predicted_cam_from_world);
  result.reason = FailureReason::kPnpFailed;
  if (!pnp.success) return result;
  for (size_t k = 0; k < keypoint_of.size(); ++k) {
    if (!pnp.inlier_mask[k]) matched[keypoint_of[k]] = kInvalidPoint3dId;
  }
  Rigid3d pose = pnp.cam_from_world;
  result.pnp_ms = timer.ElapsedMs();
  timer.Restart();
  result.num_pnp_inliers =
      OptimizeOnMatches(features, points, camera, options.pose, &matched, &pose);
  result.pnp_refine_ms = timer.ElapsedMs();
  timer.Restart();
  if (result.num_pnp_inliers < options.pnp.min_inliers) return result;

  // 3. The points of the keyframes sharing most, then the final pose.
  std::vector<point3d_t> local_points;
  {
    std::unordered_set<point3d_t> seen(matched.begin(), matched.end());
    for (frame_t kf :
         SharingKeyframes(points, matched, options.max_local_keyframes)) {
      for (point3d_t id : map.keyframe(kf).point_ids) {
        if (id != kInvalidPoint3dId && seen.insert(id).second) {
          local_points.push_back(id);
        }
      }
    }
  }
  std::sort(local_points.begin(), local_points.end());
  matching.radius_factor = options.local_radius_px;
  matching.octaves_above = 0;
  matching.nn_ratio = 0.8;
  matching.max_distance = options.local_max_distance;
  matching.check_orientation = false;
  SearchPoints(local_points, {}, points, features, grid, pose, camera,
               &options.visibility, matching, &matched);
  result.local_search_ms = timer.ElapsedMs();
  timer.Restart();
  result.num_inliers =
      OptimizeOnMatches(features, points, camera, options.pose, &matched, &pose);
  result.final_refine_ms = timer.ElapsedMs();
  if (result.num_inliers < options.min_inliers) return result;

  result.success = true;
  result.reason = FailureReason::kNone;
  result.cam_from_world = pose;
  for (int i = 0; i < num_keypoints; ++i) {
    if (matched[i] == kInvalidPoint3dId) continue;
    result.point_matches.push_back({i, matched[i]});
    auto it = neighbor_keypoint_of.find(matched[i]);
    if (it != neighbor_keypoint_of.end()) {
      result.neighbor_pairs.emplace_back(i, it->second);
    }
  }
  const std::vector<frame_t> best = SharingKeyframes(points, matched, 1);
  if (!best.empty()) result.best_keyframe = best.front();
  return result;
}

}  // namespace slamdb
