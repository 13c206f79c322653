#include "tracking/relocalizer.h"

#include <algorithm>

#include "util/check.h"

namespace slamdb {

bool RelocalizerOptions::Check() const {
  return matching.Check() && min_matches >= 4 && pnp.Check() &&
         min_pnp_inliers >= 0 && search_radius_factor > 0 &&
         num_searches >= 1 && min_inliers >= 0;
}

Relocalizer::Relocalizer(const RelocalizerOptions& options)
    : options_(options) {
  THROW_CHECK(options_.Check());
}

void Relocalizer::CacheDescriptors(const MapSnapshot& map) {
  if (cached_map_ == map) return;
  cached_map_ = map;
  cached_ids_.clear();
  cached_descriptors_.clear();
  cached_ids_.reserve(map->NumPoints());
  for (const auto& [id, point] : map->points()) cached_ids_.push_back(id);
  std::sort(cached_ids_.begin(), cached_ids_.end());
  cached_descriptors_.reserve(cached_ids_.size() * kDescriptorBytes);
  for (point3d_t id : cached_ids_) {
    const Descriptor& d = map->point(id).descriptor;
    cached_descriptors_.insert(cached_descriptors_.end(), d.begin(), d.end());
  }
}

RelocalizationResult Relocalizer::Relocalize(
    const MapSnapshot& map, const TrackingCamera& camera,
    const LocalMapOptions& local_map_options,
    const PoseOptimizationOptions& pose_options,
    const std::optional<Rigid3d>& prior, TrackedFrame* frame) {
  THROW_CHECK(map != nullptr);
  RelocalizationResult result;
  frame->ClearMatches();
  CacheDescriptors(map);
  const std::vector<DescriptorMatch> matches = MatchDescriptors(
      frame->features->descriptors, cached_descriptors_, options_.matching);
  result.num_matches = static_cast<int>(matches.size());
  if (result.num_matches < options_.min_matches) return result;

  std::vector<Eigen::Vector2d> points2d;
  std::vector<Eigen::Vector3d> points3d;
  points2d.reserve(matches.size());
  points3d.reserve(matches.size());
  for (const DescriptorMatch& m : matches) {
    const Keypoint& kp = frame->keypoint(m.index_a);
    points2d.emplace_back(kp.u, kp.v);
    points3d.push_back(map->point(cached_ids_[m.index_b]).position);
  }
  const PnpResult pnp = EstimatePosePnpRansac(points2d, points3d, camera.K(),
                                              options_.pnp, prior);
  if (!pnp.success) return result;
  result.pnp_cam_from_world = pnp.cam_from_world;
  frame->cam_from_world = pnp.cam_from_world;
  for (size_t k = 0; k < matches.size(); ++k) {
    if (pnp.inlier_mask[k]) {
      frame->point_ids[matches[k].index_a] = cached_ids_[matches[k].index_b];
    }
  }
  result.num_pnp_inliers = RefineFramePose(*map, camera, pose_options, frame);
  if (result.num_pnp_inliers < options_.min_pnp_inliers) {
    frame->ClearMatches();
    return result;
  }

  double radius_factor = options_.search_radius_factor;
  for (int s = 0; s < options_.num_searches; ++s) {
    LocalMapTrackingResult local =
        TrackLocalMap(*map, camera, local_map_options, pose_options,
                      radius_factor, options_.min_inliers, frame);
    result.num_inliers = local.stage.num_inliers;
    if (local.stage.success) {
      result.success = true;
      result.local_map = std::move(local.local_map);
      result.visible = std::move(local.visible);
      return result;
    }
    if (local.stage.num_inliers < options_.min_pnp_inliers) break;
    radius_factor = 1.0;
  }
  frame->ClearMatches();
  return result;
}

}  // namespace slamdb
