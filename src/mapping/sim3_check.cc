#include "mapping/sim3_check.h"

#include <limits>
#include <unordered_set>

#include "estimators/sim3.h"
#include "features/keypoint_grid.h"
#include "features/matcher.h"

namespace slamdb {
namespace {

// The points of the candidate and its best covisible keyframes, each once,
// in keyframe then keypoint order.
std::vector<const MapPoint*> WindowPoints(const Map& map, frame_t candidate_id,
                                          const MappingContext& context,
                                          const Sim3CheckOptions& options) {
  std::vector<frame_t> window{candidate_id};
  for (frame_t id : CovisibleKeyframes(map, candidate_id, options.window_keyframes, context)) {
    window.push_back(id);
  }
  std::unordered_set<point3d_t> seen;
  std::vector<const MapPoint*> points;
  for (frame_t id : window) {
    for (point3d_t pid : map.keyframe(id).point_ids) {
      if (pid != kInvalidPoint3dId && map.HasPoint(pid) && seen.insert(pid).second) {
        points.push_back(&map.point(pid));
      }
    }
  }
  return points;
}

}  // namespace

bool Sim3CheckOptions::Check() const {
  return window_keyframes >= 0 && neighbors_tried >= 0 && coarse_radius > 0 &&
         coarse_max_distance >= 0 && min_coarse_matches >= 0 && refine_iterations >= 0 &&
         refine_rounds >= 1 && refine_huber_chi2 > 0 && radius > 0 && max_distance >= 0 && min_matches >= 0 &&
         neighbor_radius > 0 && neighbor_max_distance >= 0 && min_neighbor_matches >= 0 &&
         confirming_neighbors >= 0 && min_distance_slack > 0 && max_distance_slack > 0 &&
         min_view_cos >= -1 && min_view_cos <= 1;
}

std::vector<ProjectionMatch> MatchByProjection(const std::vector<const MapPoint*>& points,
                                               const Keyframe& kf, const KeypointGrid& grid,
                                               const Sim3d& cam_from_world, double radius,
                                               int max_distance, const MappingContext& context,
                                               const Sim3CheckOptions& options) {
  const Eigen::Vector3d center = cam_from_world.Inverse() * Eigen::Vector3d::Zero();
  std::vector<bool> used(kf.keypoints().size(), false);
  std::vector<int> found;
  std::vector<ProjectionMatch> matches;
  for (size_t i = 0; i < points.size(); ++i) {
    const MapPoint& point = *points[i];
    const std::optional<SearchWindow> w =
        SearchWindowOf(point, cam_from_world * point.position, center, context,
                       options.min_distance_slack, options.max_distance_slack,
                       options.min_view_cos);
    if (!w) continue;
    grid.FeaturesInArea(w->u, w->v, radius * context.ScaleOf(w->level), w->level - 1, w->level,
                        &found);
    int best_dist = std::numeric_limits<int>::max();
    int best = -1;
    for (int idx : found) {
      if (used[idx]) continue;
      const int d = HammingDistance(point.descriptor.data(), kf.DescriptorOf(idx));
      if (d < best_dist) {
        best_dist = d;
        best = idx;
      }
    }
    if (best >= 0 && best_dist <= max_distance) {
      used[best] = true;
      matches.push_back({static_cast<int>(i), best});
    }
  }
  return matches;
}

namespace {

// The refinement's observations: matches[v] are those of views[v].
std::vector<Sim3ViewObservation> ObservationsOf(
    const std::vector<const MapPoint*>& points, const std::vector<const Keyframe*>& views,
    const std::vector<std::vector<ProjectionMatch>>& matches, const MappingContext& context) {
  std::vector<Sim3ViewObservation> observations;
  for (size_t v = 0; v < views.size(); ++v) {
    for (const ProjectionMatch& m : matches[v]) {
      const Keypoint& kp = views[v]->keypoints()[m.keypoint];
      observations.push_back({points[m.point]->position, static_cast<int>(v),
                              Eigen::Vector2d(kp.u, kp.v), context.Sigma2Of(kp.octave)});
    }
  }
  return observations;
}

}  // namespace

Sim3CheckResult CheckSim3ByProjection(const Map& map, frame_t keyframe_id,
                                      const Map& candidate_map, frame_t candidate_id,
                                      const Sim3d& cam_from_candidate_world,
                                      const MappingContext& context,
                                      const Sim3CheckOptions& options) {
  Sim3CheckResult result;
  const std::vector<const MapPoint*> points =
      WindowPoints(candidate_map, candidate_id, context, options);
  result.window_points = static_cast<int>(points.size());
  const Keyframe& kf = map.keyframe(keyframe_id);
  // View 0 is the keyframe, then its neighbours: x_view = T_v T_k^-1 x_k.
  // Each view's keypoint grid is built once, for all the matching below.
  std::vector<const Keyframe*> views{&kf};
  std::vector<Rigid3d> view_from_keyframe{Rigid3d()};
  for (frame_t id : CovisibleKeyframes(map, keyframe_id, options.neighbors_tried, context)) {
    views.push_back(&map.keyframe(id));
    view_from_keyframe.push_back(map.keyframe(id).cam_from_world * kf.cam_from_world.Inverse());
  }
  std::vector<KeypointGrid> grids;
  grids.reserve(views.size());
  for (const Keyframe* view : views) grids.emplace_back(view->keypoints());
  // The matches in view v under `s` (x_keyframe = s x_candidate_world).
  auto match = [&](size_t v, const Sim3d& s, double radius, int max_distance) {
    return MatchByProjection(points, *views[v], grids[v],
                             v == 0 ? s : Sim3d::FromRigid(view_from_keyframe[v]) * s, radius,
                             max_distance, context, options);
  };
  // 1. Coarse matches.
  std::vector<std::vector<ProjectionMatch>> coarse(views.size());
  for (size_t v = 0; v < views.size(); ++v) {
    coarse[v] = match(v, cam_from_candidate_world, options.coarse_radius,
                      options.coarse_max_distance);
    if (v == 0 && static_cast<int>(coarse[0].size()) < options.min_coarse_matches) break;
  }
  result.coarse_matches = static_cast<int>(coarse[0].size());
  if (result.coarse_matches < options.min_coarse_matches) return result;
  // 2. Refinement.
  Sim3d refined = RefineSim3InViews(ObservationsOf(points, views, coarse, context),
                                    view_from_keyframe, context.K, options.refine_huber_chi2,
                                    options.refine_iterations, cam_from_candidate_world);
  for (int round = 1; round < options.refine_rounds; ++round) {
    std::vector<std::vector<ProjectionMatch>> fine(views.size());
    for (size_t v = 0; v < views.size(); ++v) {
      fine[v] = match(v, refined, options.radius, options.max_distance);
    }
    refined = RefineSim3InViews(ObservationsOf(points, views, fine, context), view_from_keyframe,
                                context.K, options.refine_huber_chi2, options.refine_iterations,
                                refined);
  }
  result.cam_from_candidate_world = refined;
  // 3. Fine matches.
  result.matches = static_cast<int>(match(0, refined, options.radius, options.max_distance).size());
  if (result.matches < options.min_matches) return result;
  for (size_t v = 1; v < views.size(); ++v) {
    if (result.confirming_neighbors >= options.confirming_neighbors) break;
    ++result.neighbors_tried;
    if (static_cast<int>(match(v, refined, options.neighbor_radius, options.neighbor_max_distance)
                             .size()) >= options.min_neighbor_matches) {
      ++result.confirming_neighbors;
    }
  }
  result.passed = result.confirming_neighbors >= options.confirming_neighbors;
  return result;
}

}  // namespace slamdb
