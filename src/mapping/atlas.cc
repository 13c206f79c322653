#include "mapping/atlas.h"

#include "util/check.h"

namespace slamdb {

point3d_t MapEntry::Resolve(point3d_t point_id) const {
  // Merge chains are short; the hop limit only guards against a cycle.
  for (size_t hops = 0; hops <= replaced_by.size(); ++hops) {
    if (map.HasPoint(point_id)) return point_id;
    auto it = replaced_by.find(point_id);
    if (it == replaced_by.end()) return kInvalidPoint3dId;
    point_id = it->second;
  }
  return kInvalidPoint3dId;
}

MapEntry& Atlas::AddMap(Map map) {
  const map_t id = map.id();
  THROW_CHECK_NE(id, kInvalidMapId);
  THROW_CHECK_MSG(!HasMap(id), "map " << id << " already in the atlas");
  THROW_CHECK_GT(map.NumKeyframes(), 0u);
  auto entry = std::make_unique<MapEntry>(std::move(map));
  const std::vector<frame_t> ids = entry->map.KeyframeIds();
  entry->first_keyframe = ids.front();
  entry->num_keyframes_inserted = static_cast<int64_t>(ids.size());
  MapEntry& ref = *entry;
  maps_.emplace(id, std::move(entry));
  active_ = id;
  return ref;
}

MapEntry& Atlas::entry(map_t map_id) {
  auto it = maps_.find(map_id);
  THROW_CHECK_MSG(it != maps_.end(), "no map " << map_id);
  return *it->second;
}

const MapEntry& Atlas::entry(map_t map_id) const {
  auto it = maps_.find(map_id);
  THROW_CHECK_MSG(it != maps_.end(), "no map " << map_id);
  return *it->second;
}

MapEntry* Atlas::active() {
  return active_ == kInvalidMapId ? nullptr : maps_.at(active_).get();
}

const MapEntry* Atlas::active() const {
  return active_ == kInvalidMapId ? nullptr : maps_.at(active_).get();
}

void Atlas::Activate(map_t map_id) {
  THROW_CHECK_MSG(HasMap(map_id), "no map " << map_id);
  active_ = map_id;
}

void Atlas::RetireMerged(map_t from, map_t into) {
  THROW_CHECK_NE(from, into);
  THROW_CHECK(HasMap(from) && HasMap(into));
  maps_.erase(from);
  merged_into_[from] = into;
  active_ = into;
}

map_t Atlas::Survivor(map_t map_id) const {
  for (size_t hops = 0; hops <= merged_into_.size(); ++hops) {
    if (HasMap(map_id)) return map_id;
    auto it = merged_into_.find(map_id);
    if (it == merged_into_.end()) return kInvalidMapId;
    map_id = it->second;
  }
  return kInvalidMapId;
}

std::vector<map_t> Atlas::MapIds() const {
  std::vector<map_t> ids;
  for (const auto& [id, e] : maps_) ids.push_back(id);
  return ids;
}

}  // namespace slamdb
