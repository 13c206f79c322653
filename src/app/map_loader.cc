#include "app/map_loader.h"

#include <memory>
#include <string>

#include "util/check.h"

namespace slamdb {

Map LoadMap(const Database& db, map_t map_id,
            const std::vector<double>& scale_factors) {
  Map map(map_id);
  for (const FrameRow& row : db.ReadFramesOfAllRuns()) {
    if (!row.is_keyframe || row.map_id != map_id || !row.cam_from_world) continue;
    std::optional<FrameRecord> record = db.ReadFrameRecord(row.frame_id);
    THROW_CHECK(record.has_value());
    Keyframe kf;
    kf.frame_id = row.frame_id;
    kf.timestamp = row.timestamp;
    kf.cam_from_world = *row.cam_from_world;
    auto features = std::make_shared<FrameFeatures>();
    features->keypoints = std::move(record->keypoints);
    features->descriptors = std::move(record->descriptors);
    kf.features = std::move(features);
    map.AddKeyframe(std::move(kf));
  }
  for (const MapPointRecord& r : db.ReadMapPoints(map_id)) {
    if (r.culled) continue;
    MapPoint p;
    p.id = r.point_id;
    p.position = r.position;
    p.descriptor = r.descriptor;
    p.origin = r.origin;
    p.first_keyframe = r.created_frame_id;
    map.AddPoint(std::move(p));
  }
  for (const Observation& o : db.ReadObservations()) {
    if (!map.HasPoint(o.point_id) || !map.HasKeyframe(o.frame_id)) continue;
    const Keyframe& kf = map.keyframe(o.frame_id);
    if (o.keypoint_idx < 0 ||
        static_cast<size_t>(o.keypoint_idx) >= kf.features->size()) {
      throw InputError(db.path() + ": observation of point " +
                       std::to_string(o.point_id) + " by keypoint " +
                       std::to_string(o.keypoint_idx) + " of frame " +
                       std::to_string(o.frame_id) + ", which has " +
                       std::to_string(kf.features->size()) + " keypoints");
    }
    map.AddObservation(o.point_id, o.frame_id, o.keypoint_idx);
  }
  std::vector<point3d_t> unobserved;
  for (const auto& [id, p] : map.points()) {
    if (p.observations.empty()) unobserved.push_back(id);
  }
  for (point3d_t id : unobserved) map.ErasePoint(id);
  std::vector<point3d_t> ids;
  ids.reserve(map.NumPoints());
  for (const auto& [id, p] : map.points()) ids.push_back(id);
  for (point3d_t id : ids) map.UpdateNormalAndDepth(id, scale_factors);
  return map;
}

std::map<map_t, int> KeyframesPerMap(const Database& db) {
  std::map<map_t, int> keyframes;
  for (const MapRecord& m : db.ReadMaps()) keyframes[m.map_id] = 0;
  for (const FrameRow& row : db.ReadFramesOfAllRuns()) {
    if (row.is_keyframe && row.map_id != kInvalidMapId) ++keyframes[row.map_id];
  }
  return keyframes;
}

void WriteMapDelta(const MapDelta& delta, Database* db) {
  for (const MapPointRecord& p : delta.upserted_points) db->WriteMapPoint(p);
  db->WriteObservations(delta.added_observations);
  for (const auto& [point_id, frame_id] : delta.erased_observations) {
    db->DeleteObservation(point_id, frame_id);
  }
  for (point3d_t id : delta.culled_points) db->MarkPointCulled(id);
  for (frame_t id : delta.new_keyframes) db->UpdateKeyframeFlag(id, true);
  for (frame_t id : delta.erased_keyframes) db->UpdateKeyframeFlag(id, false);
  for (const auto& [frame_id, pose] : delta.keyframe_poses) {
    db->UpdateFramePose(frame_id, pose);
  }
}

}  // namespace slamdb
