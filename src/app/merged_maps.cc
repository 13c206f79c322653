#include "app/merged_maps.h"

namespace slamdb {

void MergedMaps::Add(map_t from, map_t into, const Sim3d& into_from_from) {
  merged_[from] = {into, into_from_from};
}

std::pair<map_t, Sim3d> MergedMaps::Survivor(map_t map_id) const {
  Sim3d moved;
  // A map merged into one merged later: follow the chain (each map is
  // merged at most once, so it ends).
  for (size_t hops = 0; hops <= merged_.size(); ++hops) {
    auto it = merged_.find(map_id);
    if (it == merged_.end()) break;
    map_id = it->second.first;
    moved = it->second.second * moved;
  }
  return {map_id, moved};
}

map_t MergedMaps::MoveToSurvivor(map_t map_id, Rigid3d* cam_from_world) const {
  const auto [survivor, moved] = Survivor(map_id);
  if (survivor != map_id) *cam_from_world = MovePose(*cam_from_world, moved);
  return survivor;
}

void MergedMaps::MoveToSurvivor(FrameRecord* record) const {
  if (record->map_id == kInvalidMapId) return;
  const auto [survivor, moved] = Survivor(record->map_id);
  if (survivor == record->map_id) return;
  record->map_id = survivor;
  if (record->cam_from_world) {
    record->cam_from_world = MovePose(*record->cam_from_world, moved);
  }
  if (record->rough_cam_from_world) {
    record->rough_cam_from_world = MovePose(*record->rough_cam_from_world, moved);
  }
}

}  // namespace slamdb
