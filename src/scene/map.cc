#include "scene/map.h"

#include <algorithm>
#include <cstring>
#include <iterator>
#include <limits>

#include "features/matcher.h"
#include "util/check.h"

namespace slamdb {

int Keyframe::NumTrackedPoints() const {
  return static_cast<int>(std::count_if(
      point_ids.begin(), point_ids.end(),
      [](point3d_t p) { return p != kInvalidPoint3dId; }));
}

void Map::AddKeyframe(Keyframe keyframe) {
  const frame_t id = keyframe.frame_id;
  THROW_CHECK_NE(id, kInvalidFrameId);
  THROW_CHECK_MSG(!HasKeyframe(id), "keyframe " << id << " already in map");
  THROW_CHECK(keyframe.features != nullptr);
  const size_t n = keyframe.features->size();
  THROW_CHECK_EQ(keyframe.features->descriptors.size(), n * kDescriptorBytes);
  if (keyframe.point_ids.empty()) keyframe.point_ids.assign(n, kInvalidPoint3dId);
  THROW_CHECK_EQ(keyframe.point_ids.size(), n);
  std::vector<point3d_t> point_ids = std::move(keyframe.point_ids);
  keyframe.point_ids.assign(n, kInvalidPoint3dId);
  keyframes_.emplace(id, std::move(keyframe));
  for (size_t i = 0; i < point_ids.size(); ++i) {
    if (point_ids[i] != kInvalidPoint3dId) {
      AddObservation(point_ids[i], id, static_cast<int32_t>(i));
    }
  }
}

void Map::AddPoint(MapPoint point) {
  THROW_CHECK_NE(point.id, kInvalidPoint3dId);
  THROW_CHECK_MSG(!HasPoint(point.id), "point " << point.id << " already in map");
  THROW_CHECK(point.observations.empty());
  points_.emplace(point.id, std::move(point));
}

void Map::AddObservation(point3d_t point_id, frame_t frame_id,
                         int32_t keypoint_idx) {
  MapPoint& p = point(point_id);
  Keyframe& kf = keyframe(frame_id);
  THROW_CHECK_GE(keypoint_idx, 0);
  THROW_CHECK_LT(static_cast<size_t>(keypoint_idx), kf.features->size());
  // A keypoint observes one point and a point is seen once per keyframe.
  const point3d_t old = kf.point_ids[keypoint_idx];
  if (old == point_id) return;
  if (old != kInvalidPoint3dId) EraseObservation(old, frame_id);
  auto it = p.observations.find(frame_id);
  if (it != p.observations.end()) {
    // Another keypoint of this keyframe saw the point: it moves, and the
    // keyframes sharing it stay the same.
    kf.point_ids[it->second] = kInvalidPoint3dId;
    it->second = keypoint_idx;
  } else {
    LinkCovisibility(p, frame_id, +1);
    p.observations.emplace(frame_id, keypoint_idx);
  }
  kf.point_ids[keypoint_idx] = point_id;
}

void Map::AddShared(frame_t a, frame_t b, int delta) {
  auto it = covisibility_.find(a);
  if (it == covisibility_.end()) {
    THROW_CHECK_GT(delta, 0);
    covisibility_[a][b] = delta;
    return;
  }
  int& n = it->second[b];
  n += delta;
  THROW_CHECK_GE(n, 0);
  if (n == 0) {
    it->second.erase(b);
    if (it->second.empty()) covisibility_.erase(it);
  }
}

void Map::LinkCovisibility(const MapPoint& point, frame_t frame_id,
                           int delta) {
  for (const auto& [other, kp] : point.observations) {
    if (other == frame_id) continue;
    AddShared(frame_id, other, delta);
    AddShared(other, frame_id, delta);
  }
}

void Map::EraseObservation(point3d_t point_id, frame_t frame_id) {
  MapPoint& p = point(point_id);
  auto it = p.observations.find(frame_id);
  if (it == p.observations.end()) return;
  Keyframe& kf = keyframe(frame_id);
  if (kf.point_ids[it->second] == point_id) {
    kf.point_ids[it->second] = kInvalidPoint3dId;
  }
  p.observations.erase(it);
  LinkCovisibility(p, frame_id, -1);
}

void Map::ErasePoint(point3d_t point_id) {
  MapPoint& p = point(point_id);
  for (const auto& [frame_id, kp] : p.observations) {
    Keyframe& kf = keyframe(frame_id);
    if (kf.point_ids[kp] == point_id) kf.point_ids[kp] = kInvalidPoint3dId;
  }
  for (auto a = p.observations.begin(); a != p.observations.end(); ++a) {
    for (auto b = std::next(a); b != p.observations.end(); ++b) {
      AddShared(a->first, b->first, -1);
      AddShared(b->first, a->first, -1);
    }
  }
  points_.erase(point_id);
}

std::vector<point3d_t> Map::EraseKeyframe(frame_t frame_id) {
  std::vector<point3d_t> erased;
  Keyframe& kf = keyframe(frame_id);
  for (point3d_t pid : kf.point_ids) {
    if (pid == kInvalidPoint3dId) continue;
    MapPoint& p = point(pid);
    if (p.observations.erase(frame_id) > 0) LinkCovisibility(p, frame_id, -1);
    if (p.observations.empty()) {
      points_.erase(pid);
      erased.push_back(pid);
    }
  }
  keyframes_.erase(frame_id);
  THROW_CHECK_MSG(covisibility_.count(frame_id) == 0,
                  "covisibility of erased keyframe " << frame_id << " left");
  return erased;
}

void Map::MergePoints(point3d_t from, point3d_t into) {
  if (from == into) return;
  const std::map<frame_t, int32_t> obs = point(from).observations;
  MapPoint& target = point(into);
  for (const auto& [frame_id, kp] : obs) {
    if (!target.observations.count(frame_id)) {
      AddObservation(into, frame_id, kp);  // Replaces `from` at that keypoint.
    }
  }
  MapPoint& source = point(from);
  target.visible += source.visible;
  target.found += source.found;
  ErasePoint(from);
}

const Keyframe& Map::keyframe(frame_t id) const {
  auto it = keyframes_.find(id);
  THROW_CHECK_MSG(it != keyframes_.end(), "no keyframe " << id);
  return it->second;
}

Keyframe& Map::keyframe(frame_t id) {
  auto it = keyframes_.find(id);
  THROW_CHECK_MSG(it != keyframes_.end(), "no keyframe " << id);
  return it->second;
}

const MapPoint& Map::point(point3d_t id) const {
  auto it = points_.find(id);
  THROW_CHECK_MSG(it != points_.end(), "no point " << id);
  return it->second;
}

MapPoint& Map::point(point3d_t id) {
  auto it = points_.find(id);
  THROW_CHECK_MSG(it != points_.end(), "no point " << id);
  return it->second;
}

std::vector<frame_t> Map::KeyframeIds() const {
  std::vector<frame_t> ids;
  ids.reserve(keyframes_.size());
  for (const auto& [id, kf] : keyframes_) ids.push_back(id);
  std::sort(ids.begin(), ids.end());
  return ids;
}

namespace {

// Most shared first, ties by id.
void SortCovisible(std::vector<std::pair<frame_t, int>>* out) {
  std::sort(out->begin(), out->end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second > b.second : a.first < b.first;
  });
}

}  // namespace

std::vector<std::pair<frame_t, int>> Map::Covisible(frame_t frame_id,
                                                    int min_shared) const {
  keyframe(frame_id);  // Throws for an unknown keyframe.
  std::vector<std::pair<frame_t, int>> out;
  auto it = covisibility_.find(frame_id);
  if (it == covisibility_.end()) return out;
  for (const auto& [id, n] : it->second) {
    if (n >= min_shared) out.emplace_back(id, n);
  }
  SortCovisible(&out);
  return out;
}

std::vector<std::pair<frame_t, int>> Map::CovisibleFromObservations(
    frame_t frame_id, int min_shared) const {
  std::unordered_map<frame_t, int> counts;
  for (point3d_t pid : keyframe(frame_id).point_ids) {
    if (pid == kInvalidPoint3dId) continue;
    for (const auto& [other, kp] : point(pid).observations) {
      if (other != frame_id) ++counts[other];
    }
  }
  std::vector<std::pair<frame_t, int>> out;
  for (const auto& [id, n] : counts) {
    if (n >= min_shared) out.emplace_back(id, n);
  }
  SortCovisible(&out);
  return out;
}

void Map::UpdateDescriptor(point3d_t point_id) {
  MapPoint& p = point(point_id);
  if (p.observations.empty()) return;
  std::vector<uint8_t> descriptors;
  descriptors.reserve(p.observations.size() * kDescriptorBytes);
  for (const auto& [frame_id, kp] : p.observations) {
    const uint8_t* d = keyframe(frame_id).DescriptorOf(kp);
    descriptors.insert(descriptors.end(), d, d + kDescriptorBytes);
  }
  const int best = MedianDescriptorIndex(descriptors);
  std::memcpy(p.descriptor.data(), DescriptorAt(descriptors, best),
              kDescriptorBytes);
}

void Map::UpdateNormalAndDepth(point3d_t point_id,
                               const std::vector<double>& scale_factors) {
  MapPoint& p = point(point_id);
  if (p.observations.empty() || scale_factors.empty()) return;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  for (const auto& [frame_id, kp] : p.observations) {
    normal += (p.position - keyframe(frame_id).Center()).normalized();
  }
  p.normal = normal.normalized();
  // The reference is the first keyframe that observes it (ORB-SLAM).
  const auto& [ref_id, ref_kp] = *p.observations.begin();
  p.SetDistanceRange(keyframe(ref_id), ref_kp, scale_factors);
}

void MapPoint::SetDistanceRange(const Keyframe& ref, int keypoint_idx,
                                const std::vector<double>& scale_factors) {
  if (scale_factors.empty()) return;
  const double dist = (position - ref.Center()).norm();
  const int level = std::clamp(ref.keypoints()[keypoint_idx].octave, 0,
                               static_cast<int>(scale_factors.size()) - 1);
  max_distance = dist * scale_factors[level];
  min_distance = max_distance / scale_factors.back();
}

const MergedMap* Map::FindMergedMap(map_t map_id) const {
  for (const MergedMap& m : merged_maps_) {
    if (m.map_id == map_id) return &m;
  }
  return nullptr;
}

double BaselineDepthRatio(const Map& map, const Rigid3d& frame_from_world,
                          const std::vector<point3d_t>& point_ids,
                          const Keyframe& reference) {
  std::vector<double> depths;
  for (point3d_t id : point_ids) {
    if (id == kInvalidPoint3dId || !map.HasPoint(id)) continue;
    depths.push_back((frame_from_world * map.point(id).position).z());
  }
  if (depths.empty()) return std::numeric_limits<double>::infinity();
  const size_t mid = depths.size() / 2;
  std::nth_element(depths.begin(), depths.begin() + mid, depths.end());
  if (!(depths[mid] > 0)) return std::numeric_limits<double>::infinity();
  const Eigen::Vector3d center =
      frame_from_world.rotation.conjugate() * -frame_from_world.translation;
  return (center - reference.Center()).norm() / depths[mid];
}

int CountTrackedPoints(const Map& map, const Keyframe& keyframe,
                       int min_observations, int extra_observations) {
  int n = 0;
  for (point3d_t id : keyframe.point_ids) {
    if (id == kInvalidPoint3dId || !map.HasPoint(id)) continue;
    const int obs = static_cast<int>(map.point(id).observations.size()) +
                    extra_observations;
    n += obs >= min_observations;
  }
  return n;
}

}  // namespace slamdb
