#include "mapping/fusion.h"

#include <limits>
#include <unordered_set>

#include "util/check.h"

namespace slamdb {
namespace {

// Unique valid point ids observed by a keyframe, in keypoint order.
std::vector<point3d_t> PointsOf(const Keyframe& kf,
                                std::unordered_set<point3d_t>* seen) {
  std::vector<point3d_t> out;
  for (point3d_t pid : kf.point_ids) {
    if (pid != kInvalidPoint3dId && seen->insert(pid).second) out.push_back(pid);
  }
  return out;
}

// The keypoint of `kf` that `point` projects onto and matches, or -1.
int FindFusionKeypoint(const MapPoint& point, const Keyframe& kf,
                       const KeypointGrid& grid, const MappingContext& context,
                       const FusionOptions& options) {
  const std::optional<SearchWindow> w =
      SearchWindowOf(point, kf.cam_from_world * point.position, kf.Center(), context,
                     options.min_distance_slack, options.max_distance_slack,
                     options.min_view_cos);
  if (!w) return -1;
  const std::vector<int> candidates = grid.FeaturesInArea(
      w->u, w->v, options.radius * context.ScaleOf(w->level), w->level - 1, w->level);
  int best_dist = std::numeric_limits<int>::max();
  int best = -1;
  for (int idx : candidates) {
    const Keypoint& kp = kf.keypoints()[idx];
    const double du = w->u - kp.u, dv = w->v - kp.v;
    if ((du * du + dv * dv) / context.Sigma2Of(kp.octave) >
        options.reprojection_chi2) {
      continue;
    }
    const int d = HammingDistance(point.descriptor.data(), kf.DescriptorOf(idx));
    if (d < best_dist) {
      best_dist = d;
      best = idx;
    }
  }
  return best_dist <= options.max_distance ? best : -1;
}

}  // namespace

bool FusionOptions::Check() const {
  return num_neighbors >= 1 && num_second_neighbors >= 0 && radius > 0 &&
         max_distance >= 0 && reprojection_chi2 > 0 &&
         min_distance_slack > 0 && max_distance_slack > 0 &&
         min_view_cos >= -1 && min_view_cos <= 1;
}

int FuseIntoKeyframe(frame_t keyframe_id,
                     const std::vector<point3d_t>& point_ids,
                     const MappingContext& context,
                     const FusionOptions& options, KeypointGridCache* grids,
                     MapEditor* editor) {
  THROW_CHECK(options.Check());
  const Map& map = editor->map();
  const Keyframe& kf = map.keyframe(keyframe_id);
  const KeypointGrid& grid = grids->Get(kf);
  int fused = 0;
  for (point3d_t pid : point_ids) {
    // Earlier merges may have removed the point or brought it here.
    if (!map.HasPoint(pid)) continue;
    const MapPoint& point = map.point(pid);
    if (point.observations.count(keyframe_id)) continue;
    const int idx = FindFusionKeypoint(point, kf, grid, context, options);
    if (idx < 0) continue;
    const point3d_t existing = kf.point_ids[idx];
    if (existing == kInvalidPoint3dId) {
      editor->AddObservation(pid, keyframe_id, idx);
    } else if (map.point(existing).observations.size() >
               point.observations.size()) {
      editor->MergePoints(pid, existing);
    } else {
      editor->MergePoints(existing, pid);
    }
    ++fused;
  }
  return fused;
}

int SearchInNeighbors(frame_t keyframe_id, const MappingContext& context,
                      const FusionOptions& options, KeypointGridCache* grids,
                      MapEditor* editor) {
  THROW_CHECK(options.Check());
  const Map& map = editor->map();
  std::vector<frame_t> targets;
  std::unordered_set<frame_t> is_target = {keyframe_id};
  for (frame_t id :
       CovisibleKeyframes(map, keyframe_id, options.num_neighbors, context)) {
    if (is_target.insert(id).second) targets.push_back(id);
  }
  const size_t num_first = targets.size();
  for (size_t i = 0; i < num_first && options.num_second_neighbors > 0; ++i) {
    for (frame_t id : CovisibleKeyframes(map, targets[i],
                                         options.num_second_neighbors, context)) {
      if (is_target.insert(id).second) targets.push_back(id);
    }
  }

  int fused = 0;
  std::unordered_set<point3d_t> seen;
  const std::vector<point3d_t> own = PointsOf(map.keyframe(keyframe_id), &seen);
  for (frame_t target : targets) {
    fused += FuseIntoKeyframe(target, own, context, options, grids, editor);
  }

  std::vector<point3d_t> candidates;
  seen.clear();
  for (frame_t target : targets) {
    const std::vector<point3d_t> pts = PointsOf(map.keyframe(target), &seen);
    candidates.insert(candidates.end(), pts.begin(), pts.end());
  }
  fused += FuseIntoKeyframe(keyframe_id, candidates, context, options, grids,
                            editor);

  seen.clear();
  for (point3d_t pid : PointsOf(map.keyframe(keyframe_id), &seen)) {
    editor->UpdateDescriptor(pid);
    editor->UpdateNormalAndDepth(pid);
  }
  return fused;
}

}  // namespace slamdb
