#include "tracking/local_map.h"

#include <algorithm>
#include <map>
#include <unordered_set>

#include "util/check.h"
#include "util/timer.h"

namespace slamdb {
namespace {

void SortUnique(std::vector<point3d_t>* ids) {
  std::sort(ids->begin(), ids->end());
  ids->erase(std::unique(ids->begin(), ids->end()), ids->end());
}

}  // namespace

bool LocalMapOptions::Check() const {
  return max_keyframes >= 1 && max_extended_keyframes >= 0 &&
         covisible_candidates >= 0 &&
         neighbors_added >= 0 && min_covisible_shared >= 1 &&
         visibility.Check() && narrow_view_cos <= 1 && narrow_radius_px > 0 &&
         wide_radius_px > 0 && octaves_below >= 0 && octaves_above >= 0 &&
         nn_ratio > 0 && nn_ratio <= 1 && max_distance >= 0;
}

LocalMap BuildLocalMap(const Map& map,
                       const std::vector<point3d_t>& matched_points,
                       const LocalMapOptions& options) {
  THROW_CHECK(options.Check());
  LocalMap local;
  std::map<frame_t, int> shared;
  for (point3d_t id : matched_points) {
    if (!map.HasPoint(id)) continue;
    for (const auto& [kf, kp] : map.point(id).observations) ++shared[kf];
  }
  std::vector<std::pair<frame_t, int>> ranked(shared.begin(), shared.end());
  // Most shared first; ties to the later keyframe (the more similar view).
  std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second > b.second : a.first > b.first;
  });
  std::unordered_set<frame_t> included;
  for (const auto& [kf, n] : ranked) {
    if (static_cast<int>(local.keyframes.size()) >= options.max_keyframes) break;
    local.keyframes.push_back(kf);
    included.insert(kf);
  }
  if (!ranked.empty()) local.best_keyframe = ranked.front().first;

  // Covisible neighbours of the first-level keyframes.
  const size_t num_first_level =
      std::min<size_t>(local.keyframes.size(), options.max_extended_keyframes);
  for (size_t k = 0; k < num_first_level; ++k) {
    if (static_cast<int>(local.keyframes.size()) >= options.max_keyframes) break;
    const std::vector<std::pair<frame_t, int>> covisible =
        map.Covisible(local.keyframes[k], options.min_covisible_shared);
    int added = 0;
    for (int c = 0; c < static_cast<int>(covisible.size()) &&
                    c < options.covisible_candidates &&
                    added < options.neighbors_added;
         ++c) {
      if (included.insert(covisible[c].first).second) {
        local.keyframes.push_back(covisible[c].first);
        ++added;
      }
    }
  }

  for (frame_t kf : local.keyframes) {
    for (point3d_t id : map.keyframe(kf).point_ids) {
      if (id != kInvalidPoint3dId) local.points.push_back(id);
    }
  }
  SortUnique(&local.points);
  return local;
}

int SearchLocalPoints(const Map& map, const LocalMap& local_map,
                      const TrackingCamera& camera,
                      const LocalMapOptions& options, double radius_factor,
                      TrackedFrame* frame, std::vector<point3d_t>* visible) {
  THROW_CHECK(options.Check());
  THROW_CHECK_GT(radius_factor, 0.0);
  const std::unordered_set<point3d_t> matched(frame->point_ids.begin(),
                                              frame->point_ids.end());
  const Eigen::Vector3d center = frame->cam_from_world.Inverse().translation;
  std::vector<ProjectedPoint> projected;
  std::vector<point3d_t> projected_ids;
  for (point3d_t id : local_map.points) {
    if (matched.count(id) || !map.HasPoint(id)) continue;
    const MapPoint& point = map.point(id);
    const std::optional<PointInView> view = ProjectIfVisible(
        point, frame->cam_from_world, center, camera, options.visibility);
    if (!view) continue;
    if (visible != nullptr) visible->push_back(id);
    ProjectedPoint p;
    p.u = view->uv.x();
    p.v = view->uv.y();
    p.octave = view->octave;
    p.radius_scale = view->view_cos > options.narrow_view_cos
                         ? options.narrow_radius_px
                         : options.wide_radius_px;
    p.descriptor = point.descriptor;
    projected.push_back(p);
    projected_ids.push_back(id);
  }
  if (projected.empty()) return 0;

  ProjectionMatchOptions matching;
  matching.radius_factor = radius_factor;
  matching.scale_factor = camera.ScaleFactor();
  matching.octaves_below = options.octaves_below;
  matching.octaves_above = options.octaves_above;
  matching.nn_ratio = options.nn_ratio;
  matching.max_distance = options.max_distance;
  matching.check_orientation = false;
  const std::vector<bool> available = frame->FreeKeypoints();
  std::vector<int> point_to_keypoint;
  const int num_matches = SearchByProjection(
      projected, frame->features->keypoints, frame->features->descriptors,
      frame->grid, matching, &point_to_keypoint, &available);
  for (size_t p = 0; p < projected.size(); ++p) {
    if (point_to_keypoint[p] >= 0) {
      frame->point_ids[point_to_keypoint[p]] = projected_ids[p];
    }
  }
  return num_matches;
}

namespace {

// One SearchLocalPoints around frame->cam_from_world with `radius_factor`
// (its visible points added to result->visible) and a pose refinement on
// all the frame's matches, each step's time added to the result's.
void SearchAndRefine(const Map& map, const TrackingCamera& camera,
                     const LocalMapOptions& options,
                     const PoseOptimizationOptions& pose_options,
                     double radius_factor, TrackedFrame* frame,
                     LocalMapTrackingResult* result) {
  Timer timer;
  SearchLocalPoints(map, result->local_map, camera, options, radius_factor,
                    frame, &result->visible);
  result->search_ms += timer.ElapsedMs();
  timer.Restart();
  result->stage.num_matches = frame->NumMatches();
  result->stage.num_inliers = RefineFramePose(map, camera, pose_options, frame);
  result->pose_ms += timer.ElapsedMs();
}

// Success with at least min_inliers; visible sorted and unique.
void Conclude(int min_inliers, LocalMapTrackingResult* result) {
  result->stage.success = result->stage.num_inliers >= min_inliers;
  result->stage.reason = result->stage.success ? FailureReason::kNone
                                               : FailureReason::kTrackingFailed;
  SortUnique(&result->visible);
}

}  // namespace

LocalMapTrackingResult TrackLocalMap(const Map& map,
                                     const TrackingCamera& camera,
                                     const LocalMapOptions& options,
                                     const PoseOptimizationOptions& pose_options,
                                     double radius_factor, int min_inliers,
                                     TrackedFrame* frame) {
  LocalMapTrackingResult result;
  const Timer timer;
  frame->DropMissingPoints(map);
  result.visible = frame->MatchedPointIds();
  result.local_map = BuildLocalMap(map, result.visible, options);
  result.build_ms = timer.ElapsedMs();
  SearchAndRefine(map, camera, options, pose_options, radius_factor, frame,
                  &result);
  Conclude(min_inliers, &result);
  return result;
}

LocalMapTrackingResult TrackLocalMapFromPose(
    const Map& map, const std::vector<point3d_t>& seed_points,
    const TrackingCamera& camera, const LocalMapOptions& options,
    const PoseOptimizationOptions& pose_options, double wide_radius_factor,
    int min_inliers, TrackedFrame* frame) {
  THROW_CHECK_GE(wide_radius_factor, 1.0);
  LocalMapTrackingResult result;
  const Timer timer;
  frame->ClearMatches();
  result.local_map = BuildLocalMap(map, seed_points, options);
  result.build_ms = timer.ElapsedMs();
  for (const double radius_factor : {wide_radius_factor, 1.0}) {
    SearchAndRefine(map, camera, options, pose_options, radius_factor, frame,
                    &result);
    if (result.stage.num_inliers == 0) break;  // No pose to search around.
  }
  Conclude(min_inliers, &result);
  if (!result.stage.success) frame->ClearMatches();
  return result;
}

}  // namespace slamdb
