// Relocalization of a lost frame in the active map (ORB-SLAM's
// Tracking::Relocalization, without a bag-of-words database): the frame's
// descriptors are matched against the representative descriptor of every
// map point, PnP + RANSAC gives a pose, a pose optimization and a local-map
// projection search (local_map.h) refine it, and the frame counts as
// relocalized with enough inliers.
//
// Thread safety: none (the descriptor table of the last map is cached).
// Deterministic for fixed inputs and options.
#pragma once

#include <optional>
#include <vector>

#include "estimators/bundle_adjustment.h"
#include "estimators/pnp.h"
#include "features/matcher.h"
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

  bool Check() const;
};

struct RelocalizationResult {
  bool success = false;
  int num_matches = 0;      // Descriptor matches to map points.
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
  // Point ids (ascending) and their descriptors, flat, for `map`.
  void CacheDescriptors(const MapSnapshot& map);

  RelocalizerOptions options_;
  MapSnapshot cached_map_;
  std::vector<point3d_t> cached_ids_;
  std::vector<uint8_t> cached_descriptors_;
};

}  // namespace slamdb
