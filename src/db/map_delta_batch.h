// The map deltas of one writer batch folded into one net change, so a point
// that several local bundle adjustments of the batch moved is written once,
// with its last values, and an observation added and erased again within the
// batch not at all. Writing the folded change leaves the tables as writing
// the deltas one after another would (Database::WriteMapPoint and the other
// calls of app's WriteMapDelta): per key the last change wins; a point culled
// after it was upserted is upserted with culled = 1. One difference: a
// keyframe erased in the batch loses every observation row it has, by one
// statement, where the deltas delete the rows they name; the two agree
// because MapEditor names every observation of an erased keyframe and the
// database holds the map's observations (deltas are its only writer).
//
// Thread safety: none; the DatabaseWriter's applying thread owns it.
#pragma once

#include <map>
#include <optional>
#include <utility>

#include "db/database.h"
#include "db/point_move_filter.h"
#include "scene/map_proposal.h"

namespace slamdb {

class MapDeltaBatch {
 public:
  // Folds `delta` in after the deltas added so far.
  void Add(const MapDelta& delta);
  bool empty() const;
  int num_deltas() const { return num_deltas_; }

  // Leaves out the point upserts `filter` defers and turns the culls of
  // deferred points into upserts of their latest records (culled); call it
  // once, right before Write.
  void DeferPointMoves(PointMoveFilter* filter);

  // Writes the net change: points, added observations, erased observations
  // (those of erased keyframes by frame), culled points, keyframe flags,
  // keyframe poses (in this order, each by id; a point is written before
  // observations naming it). Runs several statements: call it inside a
  // transaction.
  void Write(Database* db) const;

 private:
  struct PointChange {
    std::optional<MapPointRecord> upsert;  // The last upsert, with later culls.
    bool culled = false;                   // Culled, without an upsert here.
  };
  std::map<point3d_t, PointChange> points_;
  // (point, keyframe) -> keypoint, or -1 when erased.
  std::map<std::pair<point3d_t, frame_t>, int32_t> observations_;
  std::map<frame_t, bool> keyframe_flags_;
  std::map<frame_t, Rigid3d> keyframe_poses_;
  int num_deltas_ = 0;
};

}  // namespace slamdb
