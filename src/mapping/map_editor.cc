#include "mapping/map_editor.h"

#include <algorithm>
#include <unordered_set>

#include "util/check.h"

namespace slamdb {

MapPointRecord ToMapPointRecord(const MapPoint& point, map_t map_id) {
  MapPointRecord r;
  r.point_id = point.id;
  r.map_id = map_id;
  r.position = point.position;
  r.origin = point.origin;
  r.created_frame_id = point.first_keyframe;
  r.descriptor = point.descriptor;
  r.culled = false;
  return r;
}

MapEditor::MapEditor(Map* map, const std::vector<double>& scale_factors)
    : map_(map), scale_factors_(scale_factors) {
  THROW_CHECK(map_ != nullptr);
}

void MapEditor::MarkAllAsNew() {
  for (frame_t id : map_->KeyframeIds()) {
    if (std::find(new_keyframes_.begin(), new_keyframes_.end(), id) ==
        new_keyframes_.end()) {
      new_keyframes_.push_back(id);
    }
  }
  for (const auto& [pid, point] : map_->points()) {
    point_existed_[pid] = false;
    for (const auto& [frame_id, kp] : point.observations) {
      observation_before_[{pid, frame_id}] = -1;
    }
  }
}

int32_t MapEditor::CurrentKeypoint(point3d_t point_id, frame_t frame_id) const {
  if (!map_->HasPoint(point_id)) return -1;
  const auto& obs = map_->point(point_id).observations;
  auto it = obs.find(frame_id);
  return it == obs.end() ? -1 : it->second;
}

void MapEditor::TouchPoint(point3d_t point_id) {
  point_existed_.emplace(point_id, map_->HasPoint(point_id));
}

void MapEditor::TouchObservation(point3d_t point_id, frame_t frame_id) {
  observation_before_.emplace(std::make_pair(point_id, frame_id),
                              CurrentKeypoint(point_id, frame_id));
  TouchPoint(point_id);
}

void MapEditor::TouchObservationsOf(point3d_t point_id) {
  for (const auto& [frame_id, kp] : map_->point(point_id).observations) {
    TouchObservation(point_id, frame_id);
  }
}

void MapEditor::AddKeyframe(Keyframe keyframe) {
  const frame_t id = keyframe.frame_id;
  for (point3d_t pid : keyframe.point_ids) {
    if (pid == kInvalidPoint3dId) continue;
    TouchObservation(pid, id);
    // Map::AddKeyframe resolves a point listed twice by keeping the last
    // keypoint; both are (point, id) pairs, so touching once suffices.
  }
  map_->AddKeyframe(std::move(keyframe));
  new_keyframes_.push_back(id);
}

void MapEditor::AddPoint(MapPoint point) {
  TouchPoint(point.id);
  map_->AddPoint(std::move(point));
}

void MapEditor::AdoptPoint(MapPoint point) {
  THROW_CHECK(point.observations.empty());
  point_existed_.emplace(point.id, true);
  map_->AddPoint(std::move(point));
}

void MapEditor::AdoptKeyframe(Keyframe keyframe) {
  const frame_t id = keyframe.frame_id;
  THROW_CHECK(!map_->HasKeyframe(id));
  for (size_t k = 0; k < keyframe.point_ids.size(); ++k) {
    const point3d_t pid = keyframe.point_ids[k];
    // A point listed twice keeps its last keypoint, in the map as in the
    // database.
    if (pid != kInvalidPoint3dId) observation_before_[{pid, id}] = static_cast<int32_t>(k);
  }
  map_->AddKeyframe(std::move(keyframe));
  moved_keyframes_.insert(id);
}

void MapEditor::AddObservation(point3d_t point_id, frame_t frame_id,
                               int32_t keypoint_idx) {
  const Keyframe& kf = map_->keyframe(frame_id);
  THROW_CHECK_GE(keypoint_idx, 0);
  THROW_CHECK_LT(static_cast<size_t>(keypoint_idx), kf.point_ids.size());
  const point3d_t old = kf.point_ids[keypoint_idx];
  if (old != kInvalidPoint3dId) TouchObservation(old, frame_id);
  TouchObservation(point_id, frame_id);
  map_->AddObservation(point_id, frame_id, keypoint_idx);
}

void MapEditor::ErasePoint(point3d_t point_id) {
  TouchObservationsOf(point_id);
  map_->ErasePoint(point_id);
}

bool MapEditor::EraseObservation(point3d_t point_id, frame_t frame_id,
                                 int min_remaining) {
  if (CurrentKeypoint(point_id, frame_id) < 0) return false;
  TouchObservation(point_id, frame_id);
  map_->EraseObservation(point_id, frame_id);
  if (static_cast<int>(map_->point(point_id).observations.size()) <
      min_remaining) {
    ErasePoint(point_id);
    return true;
  }
  return false;
}

void MapEditor::EraseKeyframe(frame_t frame_id, int min_remaining) {
  // Unique points in keypoint order (deterministic).
  std::vector<point3d_t> points;
  std::unordered_set<point3d_t> seen;
  for (point3d_t pid : map_->keyframe(frame_id).point_ids) {
    if (pid != kInvalidPoint3dId && seen.insert(pid).second) {
      points.push_back(pid);
    }
  }
  for (point3d_t pid : points) {
    EraseObservation(pid, frame_id, std::max(min_remaining, 1));
  }
  map_->EraseKeyframe(frame_id);
  erased_keyframes_.push_back(frame_id);
  moved_keyframes_.erase(frame_id);
}

void MapEditor::MergePoints(point3d_t from, point3d_t into) {
  if (from == into) return;
  TouchObservationsOf(from);
  TouchObservationsOf(into);
  // Where `into` is not observed yet, `from`'s keypoint is re-pointed to it.
  for (const auto& [frame_id, kp] : map_->point(from).observations) {
    TouchObservation(into, frame_id);
  }
  map_->MergePoints(from, into);
  merges_.emplace_back(from, into);
  UpdateDescriptor(into);
  UpdateNormalAndDepth(into);
}

void MapEditor::SetPointPosition(point3d_t point_id,
                                 const Eigen::Vector3d& position) {
  TouchPoint(point_id);
  map_->point(point_id).position = position;
}

void MapEditor::SetKeyframePose(frame_t frame_id,
                                const Rigid3d& cam_from_world) {
  map_->keyframe(frame_id).cam_from_world = cam_from_world;
  moved_keyframes_.insert(frame_id);
}

void MapEditor::UpdateDescriptor(point3d_t point_id) {
  TouchPoint(point_id);
  map_->UpdateDescriptor(point_id);
}

void MapEditor::UpdateNormalAndDepth(point3d_t point_id) {
  TouchPoint(point_id);
  map_->UpdateNormalAndDepth(point_id, scale_factors_);
}

void MapEditor::BeginCorrection() {
  if (pre_correction_poses_) return;
  pre_correction_poses_.emplace();
  for (const auto& [id, kf] : map_->keyframes()) {
    pre_correction_poses_->emplace(id, kf.cam_from_world);
  }
}

MapDelta MapEditor::Finish() const {
  MapDelta delta;
  delta.map_id = map_->id();

  std::vector<point3d_t> touched;
  touched.reserve(point_existed_.size());
  for (const auto& [pid, existed] : point_existed_) touched.push_back(pid);
  std::sort(touched.begin(), touched.end());
  for (point3d_t pid : touched) {
    if (map_->HasPoint(pid)) {
      delta.upserted_points.push_back(
          ToMapPointRecord(map_->point(pid), map_->id()));
    } else if (point_existed_.at(pid)) {
      delta.culled_points.push_back(pid);
    }
  }

  // observation_before_ is a std::map: sorted by (point, keyframe).
  for (const auto& [key, before] : observation_before_) {
    const int32_t after = CurrentKeypoint(key.first, key.second);
    if (before == after) continue;
    // A moved observation is only "added": it replaces the old one with the
    // same (point, keyframe) key.
    if (after < 0) {
      delta.erased_observations.emplace_back(key.first, key.second);
    } else {
      Observation o;
      o.point_id = key.first;
      o.frame_id = key.second;
      o.keypoint_idx = after;
      delta.added_observations.push_back(o);
    }
  }

  std::set<frame_t> posed(moved_keyframes_);
  for (frame_t id : new_keyframes_) {
    if (map_->HasKeyframe(id)) {
      delta.new_keyframes.push_back(id);
      posed.insert(id);
    }
  }
  const std::set<frame_t> added(new_keyframes_.begin(), new_keyframes_.end());
  for (frame_t id : erased_keyframes_) {
    if (!added.count(id)) delta.erased_keyframes.push_back(id);
  }
  std::sort(delta.erased_keyframes.begin(), delta.erased_keyframes.end());
  for (frame_t id : posed) {
    if (!map_->HasKeyframe(id)) continue;
    const Rigid3d& pose = map_->keyframe(id).cam_from_world;
    delta.keyframe_poses.emplace_back(id, pose);
    if (!pre_correction_poses_) continue;
    auto before = pre_correction_poses_->find(id);
    if (before != pre_correction_poses_->end() &&
        (before->second.translation != pose.translation ||
         before->second.rotation.coeffs() != pose.rotation.coeffs())) {
      delta.corrected_keyframes.emplace_back(id, before->second);
    }
  }
  return delta;
}

}  // namespace slamdb
