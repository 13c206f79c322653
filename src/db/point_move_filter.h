// Which map point upserts the DatabaseWriter writes at once and which it
// defers: every local bundle adjustment moves the points of its window a
// little, and most of those moves are far below anything a reader of the
// database (a resumed run, the export) could tell from the last written
// position. A point whose upsert changes only its position, by at most
// `threshold` (map units, Euclidean) from the position last written, is
// deferred: its latest record is kept here and written later. Everything
// else is written at once: new points (observations name them), points whose
// map, origin, creating frame, descriptor or culled flag changed, and points
// moved further than `threshold` from their written position (the moves add
// up until one crosses it). A point culled while deferred is upserted with
// its latest record, culled, instead of only flagged.
//
// So after every commit each committed point is within `threshold` of its
// latest position, and once the deferred records are written (TakeDeferred:
// the writer's Flush, Close and every job that is not a frame or a map delta)
// the tables are those of writing every upsert.
//
// The map's initializer scales the first map to median depth 1, so the
// default threshold (see DatabaseWriterOptions) is a fraction of that.
//
// Thread safety: none; the writer's applying thread owns it.
#pragma once

#include <optional>
#include <unordered_map>
#include <vector>

#include "scene/map_point.h"

namespace slamdb {

class PointMoveFilter {
 public:
  // threshold >= 0; 0 defers only upserts that change nothing.
  explicit PointMoveFilter(double threshold);

  // One upsert of a folded batch, about to be written: returns true when it
  // is deferred (the caller leaves it out), false when the caller writes it
  // now (it then counts as written).
  bool Defer(const MapPointRecord& point);
  // A cull about to be written for `point_id`: the point's deferred record
  // with culled set, for the caller to upsert instead of MarkPointCulled, or
  // nullopt when none is deferred (the caller marks the row culled).
  std::optional<MapPointRecord> TakeCulled(point3d_t point_id);

  // The deferred records, by id, forgotten here: the caller writes them, and
  // they count as written.
  std::vector<MapPointRecord> TakeDeferred();
  bool has_deferred() const { return !deferred_.empty(); }
  size_t num_deferred() const { return deferred_.size(); }

 private:
  double threshold_;
  // The last record written of every live point the writer wrote.
  std::unordered_map<point3d_t, MapPointRecord> written_;
  // The latest record of every deferred point.
  std::unordered_map<point3d_t, MapPointRecord> deferred_;
};

}  // namespace slamdb
