#include "tracking/relocalizer.h"

#include <algorithm>

#include "place/node_matching.h"
#include "util/check.h"

namespace slamdb {

bool RelocalizerOptions::Check() const {
  return matching.Check() && min_matches >= 4 && pnp.Check() &&
         min_pnp_inliers >= 0 && search_radius_factor > 0 &&
         num_searches >= 1 && min_inliers >= 0 && database.Check() &&
         candidates.Check() && node_levels_up >= 0 && bow_nn_ratio > 0 &&
         bow_nn_ratio <= 1;
}

Relocalizer::Relocalizer(const RelocalizerOptions& options)
    : options_(options) {
  THROW_CHECK(options_.Check());
  if (options_.vocabulary != nullptr) {
    THROW_CHECK(!options_.vocabulary->empty());
    database_ = std::make_unique<KeyframeDatabase>(
        options_.vocabulary->NumWords(), options_.database);
  }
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

void Relocalizer::SyncDatabase(const MapSnapshot& map) {
  if (synced_map_ == map) return;
  synced_map_ = map;
  std::vector<frame_t> gone;
  for (const auto& [id, nodes] : keyframe_nodes_) {
    if (!map->HasKeyframe(id)) gone.push_back(id);
  }
  for (frame_t id : gone) {
    database_->Erase(id);
    keyframe_nodes_.erase(id);
  }
  // Keyframes keep their features, so a keyframe indexed once stays right.
  for (frame_t id : map->KeyframeIds()) {
    if (keyframe_nodes_.count(id) > 0) continue;
    const FrameFeatures& features = *map->keyframe(id).features;
    BowVector bow;
    FeatureVector nodes;
    options_.vocabulary->Transform(features.descriptors.data(), features.size(),
                                   options_.node_levels_up, &bow, &nodes);
    database_->Add(map->id(), id, bow);
    keyframe_nodes_[id] = std::move(nodes);
  }
}

std::vector<frame_t> Relocalizer::Candidates(const Map& map,
                                             const BowVector& bow) const {
  PlaceQuery query;
  query.map_id = map.id();
  query.max_results = 50;
  return BestOfCovisibilityGroups(database_->Query(bow, query), map, options_.candidates);
}

Relocalizer::Correspondences Relocalizer::MatchByNodes(
    const Map& map, frame_t keyframe_id, const TrackedFrame& frame,
    const FeatureVector& frame_nodes) const {
  const Keyframe& keyframe = map.keyframe(keyframe_id);
  NodeMatchOptions options;
  options.nn_ratio = options_.bow_nn_ratio;
  Correspondences matches;
  for (const auto& [kf_idx, frame_idx] : MatchUnderSameNodes(
           keyframe_nodes_.at(keyframe_id), *keyframe.features, MappedKeypoints(map, keyframe),
           frame_nodes, *frame.features, {}, options)) {
    matches.emplace_back(frame_idx, keyframe.point_ids[kf_idx]);
  }
  return matches;
}

Relocalizer::Correspondences Relocalizer::MatchExhaustively(
    const MapSnapshot& map, const TrackedFrame& frame) {
  CacheDescriptors(map);
  Correspondences matches;
  for (const DescriptorMatch& m : MatchDescriptors(
           frame.features->descriptors, cached_descriptors_, options_.matching)) {
    matches.emplace_back(m.index_a, cached_ids_[m.index_b]);
  }
  return matches;
}

bool Relocalizer::Register(const Map& map, const TrackingCamera& camera,
                           const LocalMapOptions& local_map_options,
                           const PoseOptimizationOptions& pose_options,
                           const std::optional<Rigid3d>& prior,
                           const Correspondences& matches, TrackedFrame* frame,
                           RelocalizationResult* result) const {
  frame->ClearMatches();
  result->num_matches = std::max(result->num_matches, static_cast<int>(matches.size()));
  if (static_cast<int>(matches.size()) < options_.min_matches) return false;
  std::vector<Eigen::Vector2d> points2d;
  std::vector<Eigen::Vector3d> points3d;
  points2d.reserve(matches.size());
  points3d.reserve(matches.size());
  for (const auto& [keypoint_idx, point_id] : matches) {
    const Keypoint& kp = frame->keypoint(keypoint_idx);
    points2d.emplace_back(kp.u, kp.v);
    points3d.push_back(map.point(point_id).position);
  }
  const PnpResult pnp = EstimatePosePnpRansac(points2d, points3d, camera.K(),
                                              options_.pnp, prior);
  if (!pnp.success) return false;
  if (!result->pnp_cam_from_world) result->pnp_cam_from_world = pnp.cam_from_world;
  frame->cam_from_world = pnp.cam_from_world;
  for (size_t k = 0; k < matches.size(); ++k) {
    if (pnp.inlier_mask[k]) frame->point_ids[matches[k].first] = matches[k].second;
  }
  const int pnp_inliers = RefineFramePose(map, camera, pose_options, frame);
  result->num_pnp_inliers = std::max(result->num_pnp_inliers, pnp_inliers);
  if (pnp_inliers < options_.min_pnp_inliers) {
    frame->ClearMatches();
    return false;
  }
  double radius_factor = options_.search_radius_factor;
  for (int s = 0; s < options_.num_searches; ++s) {
    LocalMapTrackingResult local =
        TrackLocalMap(map, camera, local_map_options, pose_options,
                      radius_factor, options_.min_inliers, frame);
    result->num_inliers = local.stage.num_inliers;
    if (local.stage.success) {
      result->success = true;
      result->pnp_cam_from_world = pnp.cam_from_world;
      result->local_map = std::move(local.local_map);
      result->visible = std::move(local.visible);
      return true;
    }
    if (local.stage.num_inliers < options_.min_pnp_inliers) break;
    radius_factor = 1.0;
  }
  frame->ClearMatches();
  return false;
}

RelocalizationResult Relocalizer::Relocalize(
    const MapSnapshot& map, const TrackingCamera& camera,
    const LocalMapOptions& local_map_options,
    const PoseOptimizationOptions& pose_options,
    const std::optional<Rigid3d>& prior, TrackedFrame* frame) {
  THROW_CHECK(map != nullptr);
  RelocalizationResult result;
  frame->ClearMatches();
  if (database_ != nullptr) {
    SyncDatabase(map);
    BowVector bow;
    FeatureVector nodes;
    options_.vocabulary->Transform(frame->features->descriptors.data(),
                                   frame->features->size(),
                                   options_.node_levels_up, &bow, &nodes);
    const std::vector<frame_t> candidates = Candidates(*map, bow);
    result.num_candidates = static_cast<int>(candidates.size());
    for (frame_t keyframe_id : candidates) {
      if (Register(*map, camera, local_map_options, pose_options, prior,
                   MatchByNodes(*map, keyframe_id, *frame, nodes), frame,
                   &result)) {
        return result;
      }
    }
    if (!options_.exhaustive_fallback) return result;
  }
  Register(*map, camera, local_map_options, pose_options, prior,
           MatchExhaustively(map, *frame), frame, &result);
  return result;
}

}  // namespace slamdb
