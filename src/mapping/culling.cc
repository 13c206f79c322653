#include "mapping/culling.h"

#include <unordered_set>

#include "util/check.h"

namespace slamdb {

bool PointCullingOptions::Check() const {
  return min_found_ratio >= 0 && min_found_ratio <= 1 &&
         observation_check_after >= 0 && max_observations_to_cull >= 0 &&
         watch_keyframes >= 1;
}

std::vector<point3d_t> CullRecentPoints(int64_t current_index,
                                        const PointCullingOptions& options,
                                        std::vector<RecentPoint>* recent,
                                        MapEditor* editor) {
  THROW_CHECK(options.Check());
  std::vector<point3d_t> culled;
  std::vector<RecentPoint> kept;
  const Map& map = editor->map();
  for (const RecentPoint& r : *recent) {
    if (!map.HasPoint(r.point_id)) continue;
    const MapPoint& p = map.point(r.point_id);
    const int64_t age = current_index - r.created_index;
    const bool cull =
        p.FoundRatio() < options.min_found_ratio ||
        (age >= options.observation_check_after &&
         static_cast<int>(p.observations.size()) <=
             options.max_observations_to_cull);
    if (cull) {
      editor->ErasePoint(r.point_id);
      culled.push_back(r.point_id);
    } else if (age < options.watch_keyframes) {
      kept.push_back(r);
    }
  }
  recent->swap(kept);
  return culled;
}

bool KeyframeCullingOptions::Check() const {
  return redundant_ratio >= 0 && redundant_ratio <= 1 &&
         min_other_observers >= 1 && octave_slack >= 0 &&
         max_checked_keyframes >= 1;
}

bool IsRedundantKeyframe(const Map& map, frame_t frame_id,
                         const KeyframeCullingOptions& options) {
  const Keyframe& kf = map.keyframe(frame_id);
  int num_points = 0;
  int num_redundant = 0;
  for (size_t i = 0; i < kf.point_ids.size(); ++i) {
    const point3d_t pid = kf.point_ids[i];
    if (pid == kInvalidPoint3dId) continue;
    ++num_points;
    const MapPoint& p = map.point(pid);
    if (static_cast<int>(p.observations.size()) <= options.min_other_observers) {
      continue;
    }
    const int octave = kf.keypoints()[i].octave;
    int others = 0;
    for (const auto& [other_id, kp] : p.observations) {
      if (other_id == frame_id) continue;
      if (map.keyframe(other_id).keypoints()[kp].octave <=
          octave + options.octave_slack) {
        if (++others >= options.min_other_observers) break;
      }
    }
    if (others >= options.min_other_observers) ++num_redundant;
  }
  return num_redundant > options.redundant_ratio * num_points;
}

std::vector<frame_t> CullRedundantKeyframes(
    frame_t current_keyframe, frame_t protected_keyframe,
    const MappingContext& context, const KeyframeCullingOptions& options,
    int min_observations_after_erase, MapEditor* editor) {
  THROW_CHECK(options.Check());
  const Map& map = editor->map();
  std::vector<frame_t> erased;
  const std::vector<frame_t> local =
      CovisibleKeyframes(map, current_keyframe, 0, context);
  int checked = 0;
  for (frame_t id : local) {
    if (++checked > options.max_checked_keyframes) break;
    if (id == current_keyframe || id == protected_keyframe) continue;
    if (!map.HasKeyframe(id)) continue;
    if (!IsRedundantKeyframe(map, id, options)) continue;
    editor->EraseKeyframe(id, min_observations_after_erase);
    erased.push_back(id);
  }
  return erased;
}

}  // namespace slamdb
