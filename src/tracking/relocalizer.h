// Relocalization of a lost frame in the active map (ORB-SLAM's
// Tracking::Relocalization). With a vocabulary (place/), the map's keyframes
// are in a keyframe database and the frame's BoW vector picks candidate
// keyframes (ORB-SLAM's DetectRelocalizationCandidates: the best-scored
// keyframes of the best covisibility groups); the frame is matched to each
// candidate's map points under the same vocabulary nodes (SearchByBoW), so
// the cost follows the candidates, not the map. Without a vocabulary (or
// with exhaustive_fallback when no candidate works), the frame's descriptors
// are matched against the representative descriptor of every map point. Then
// PnP + RANSAC gives a pose, a pose optimization and a local-map projection
// search (local_map.h) refine it, and the frame counts as relocalized with
// enough inliers.
//
// Thread safety: none (the database and descriptor table of the last map
// are cached). Deterministic for fixed inputs and options.
#pragma once

#include <optional>
#include <vector>

#include <memory>
#include <unordered_map>

#include "estimators/bundle_adjustment.h"
#include "estimators/pnp.h"
#include "features/matcher.h"
#include "place/candidate_groups.h"
#include "place/keyframe_database.h"
#include "place/vocabulary.h"
#include "scene/map_proposal.h"
#include "tracking/local_map.h"
#include "estimators/projection.h"
#include "tracking/tracked_frame.h"

namespace slamdb {

struct RelocalizerOptions {
  // Frame descriptors against map point descriptors (ORB-SLAM's
  // relocalization: ratio 0.75, TH_LOW).
  DescriptorMatchOptions matching;
  // Fewer descriptor matches than this: no PnP attempt (ORB-SLAM: 15).
  int min_matches = 15;
  PnpOptions pnp;
  // Inliers of the pose optimization after PnP needed to go on (ORB-SLAM 10).
  int min_pnp_inliers = 10;
  // Local-map search radius factor of the first search (the pose is rough);
  // the second search, when the first leaves the frame short of
  // min_inliers, uses factor 1 around the refined pose.
  double search_radius_factor = 3.0;
  int num_searches = 2;
  // Inliers after the local-map search for success (ORB-SLAM: 50).
  int min_inliers = 50;

  // Place recognition; null: exhaustive matching only.
  std::shared_ptr<const Vocabulary> vocabulary;
  KeyframeDatabaseOptions database;
  // Candidate keyframes tried, best covisibility groups first (ORB-SLAM: 10
  // neighbours, 0.75; at most 8 here).
  CandidateGroupOptions candidates = {10, 0.75, 8};
  // Frame keypoints matched to a candidate's map points under the same node
  // this many levels above the vocabulary's words (ORB-SLAM: 4 of 6 levels),
  // with ratio 0.75, TH_LOW and the rotation check (ORB-SLAM's SearchByBoW).
  int node_levels_up = 2;
  double bow_nn_ratio = 0.75;
  // When no candidate relocalizes the frame, try exhaustive matching too
  // (its cost grows with the map).
  bool exhaustive_fallback = false;

  bool Check() const;
};

struct RelocalizationResult {
  bool success = false;
  int num_candidates = 0;   // Keyframes place recognition proposed.
  int num_matches = 0;      // Descriptor matches to map points (the best
                            // candidate's with place recognition).
  int num_pnp_inliers = 0;  // After PnP and the first pose optimization.
  int num_inliers = 0;      // After the local-map search.
  // The PnP pose when PnP succeeded (the frame's rough pose).
  std::optional<Rigid3d> pnp_cam_from_world;
  // As TrackLocalMap reports them, on success.
  LocalMap local_map;
  std::vector<point3d_t> visible;
};

class Relocalizer {
 public:
  explicit Relocalizer(const RelocalizerOptions& options);

  // Relocalizes `frame` in `map`; `prior` (e.g. the last tracked pose) is
  // one more PnP hypothesis. On success frame->cam_from_world and its
  // matches are the relocalized pose and inliers; on failure the frame's
  // matches are cleared. Precondition: map is not null.
  RelocalizationResult Relocalize(const MapSnapshot& map,
                                  const TrackingCamera& camera,
                                  const LocalMapOptions& local_map_options,
                                  const PoseOptimizationOptions& pose_options,
                                  const std::optional<Rigid3d>& prior,
                                  TrackedFrame* frame);

 private:
  // Frame keypoint -> map point correspondences.
  using Correspondences = std::vector<std::pair<int, point3d_t>>;

  // Point ids (ascending) and their descriptors, flat, for `map`.
  void CacheDescriptors(const MapSnapshot& map);
  // Brings the keyframe database to `map`'s keyframes.
  void SyncDatabase(const MapSnapshot& map);
  // Place-recognition candidates for a frame with BoW vector `bow`.
  std::vector<frame_t> Candidates(const Map& map, const BowVector& bow) const;
  // SearchByBoW between keyframe `keyframe_id` and the frame.
  Correspondences MatchByNodes(const Map& map, frame_t keyframe_id,
                               const TrackedFrame& frame,
                               const FeatureVector& frame_nodes) const;
  Correspondences MatchExhaustively(const MapSnapshot& map,
                                    const TrackedFrame& frame);
  // PnP, pose optimization and local-map search from `matches`; fills
  // `result` (success, inliers, pose) and the frame; clears the frame's
  // matches on failure.
  bool Register(const Map& map, const TrackingCamera& camera,
                const LocalMapOptions& local_map_options,
                const PoseOptimizationOptions& pose_options,
                const std::optional<Rigid3d>& prior,
                const Correspondences& matches, TrackedFrame* frame,
                RelocalizationResult* result) const;

  RelocalizerOptions options_;
  MapSnapshot cached_map_;
  std::vector<point3d_t> cached_ids_;
  std::vector<uint8_t> cached_descriptors_;
  // Place recognition over the keyframes of synced_map_.
  std::unique_ptr<KeyframeDatabase> database_;
  MapSnapshot synced_map_;
  std::unordered_map<frame_t, FeatureVector> keyframe_nodes_;
};

}  // namespace slamdb
