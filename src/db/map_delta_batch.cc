#include "db/map_delta_batch.h"

#include <set>
#include <vector>

namespace slamdb {

void MapDeltaBatch::Add(const MapDelta& delta) {
  ++num_deltas_;
  // A delta's lists are disjoint (MapEditor::Finish), so their order here
  // does not matter; across deltas the later change of a key wins.
  for (const MapPointRecord& p : delta.upserted_points) {
    PointChange& c = points_[p.point_id];
    c.upsert = p;
    c.culled = false;
  }
  for (point3d_t id : delta.culled_points) {
    PointChange& c = points_[id];
    if (c.upsert) {
      c.upsert->culled = true;
    } else {
      c.culled = true;
    }
  }
  for (const Observation& o : delta.added_observations) {
    observations_[{o.point_id, o.frame_id}] = o.keypoint_idx;
  }
  for (const auto& key : delta.erased_observations) observations_[key] = -1;
  for (frame_t id : delta.new_keyframes) keyframe_flags_[id] = true;
  for (frame_t id : delta.erased_keyframes) keyframe_flags_[id] = false;
  for (const auto& [frame_id, pose] : delta.keyframe_poses) {
    keyframe_poses_.insert_or_assign(frame_id, pose);
  }
}

bool MapDeltaBatch::empty() const { return num_deltas_ == 0; }

void MapDeltaBatch::DeferPointMoves(PointMoveFilter* filter) {
  for (auto it = points_.begin(); it != points_.end();) {
    PointChange& c = it->second;
    if (c.upsert) {
      if (filter->Defer(*c.upsert)) {
        it = points_.erase(it);
        continue;
      }
    } else if (c.culled) {
      if (std::optional<MapPointRecord> upsert = filter->TakeCulled(it->first)) {
        c.upsert = std::move(upsert);
        c.culled = false;
      }
    }
    ++it;
  }
}

void MapDeltaBatch::Write(Database* db) const {
  std::vector<point3d_t> culled;
  std::vector<MapPointRecord> upserts;
  for (const auto& [id, c] : points_) {
    if (c.upsert) {
      upserts.push_back(*c.upsert);
    } else if (c.culled) {
      culled.push_back(id);
    }
  }
  db->WriteMapPoints(upserts);
  // Keyframes erased in the batch lose all their observations (MapEditor's
  // EraseKeyframe erases each, so the batch names every one the database
  // holds): one statement each instead of one per observation. A keyframe
  // that observes a point again after it was erased (not made by MapEditor)
  // keeps the row deletes.
  std::set<frame_t> erased_frames;
  for (const auto& [id, is_keyframe] : keyframe_flags_) {
    if (!is_keyframe) erased_frames.insert(id);
  }
  std::vector<Observation> added;
  for (const auto& [key, keypoint] : observations_) {
    if (keypoint >= 0) {
      added.push_back({key.first, key.second, keypoint});
      erased_frames.erase(key.second);
    }
  }
  db->WriteObservations(added);
  for (const auto& [key, keypoint] : observations_) {
    if (keypoint < 0 && !erased_frames.count(key.second)) {
      db->DeleteObservation(key.first, key.second);
    }
  }
  for (frame_t id : erased_frames) db->DeleteObservationsOfFrame(id);
  for (point3d_t id : culled) db->MarkPointCulled(id);
  for (const auto& [id, is_keyframe] : keyframe_flags_) db->UpdateKeyframeFlag(id, is_keyframe);
  for (const auto& [id, pose] : keyframe_poses_) db->UpdateFramePose(id, pose);
}

}  // namespace slamdb
