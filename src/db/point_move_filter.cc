#include "db/point_move_filter.h"

#include <algorithm>

#include "util/check.h"

namespace slamdb {

namespace {

// Every column but the position is the same.
bool SameButPosition(const MapPointRecord& a, const MapPointRecord& b) {
  return a.map_id == b.map_id && a.origin == b.origin &&
         a.created_frame_id == b.created_frame_id && a.descriptor == b.descriptor &&
         a.culled == b.culled;
}

}  // namespace

PointMoveFilter::PointMoveFilter(double threshold) : threshold_(threshold) {
  THROW_CHECK_GE(threshold, 0);
}

bool PointMoveFilter::Defer(const MapPointRecord& point) {
  const auto written = written_.find(point.point_id);
  if (written != written_.end() && SameButPosition(written->second, point) &&
      (point.position - written->second.position).norm() <= threshold_) {
    deferred_.insert_or_assign(point.point_id, point);
    return true;
  }
  deferred_.erase(point.point_id);
  if (point.culled) {
    written_.erase(point.point_id);  // Not upserted again while culled.
  } else {
    written_.insert_or_assign(point.point_id, point);
  }
  return false;
}

std::optional<MapPointRecord> PointMoveFilter::TakeCulled(point3d_t point_id) {
  written_.erase(point_id);
  const auto deferred = deferred_.find(point_id);
  if (deferred == deferred_.end()) return std::nullopt;
  MapPointRecord upsert = deferred->second;
  upsert.culled = true;
  deferred_.erase(deferred);
  return upsert;
}

std::vector<MapPointRecord> PointMoveFilter::TakeDeferred() {
  std::vector<MapPointRecord> points;
  points.reserve(deferred_.size());
  for (auto& [id, point] : deferred_) {
    written_.insert_or_assign(id, point);
    points.push_back(point);
  }
  deferred_.clear();
  // By id, so the writes (and the database) do not depend on hashing.
  std::sort(points.begin(), points.end(),
            [](const MapPointRecord& a, const MapPointRecord& b) { return a.point_id < b.point_id; });
  return points;
}

}  // namespace slamdb
