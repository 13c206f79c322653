// The SLAM map: keyframes and map points owned by value, keyed by id; they
// refer to each other by id only (no pointer graph). Covisibility is derived
// on demand from shared observations, so there is no second structure to
// keep consistent.
//
// Thread safety: none. One owner mutates a Map (the mapping stage); other
// stages read copies or snapshots handed out by that owner.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <unordered_map>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "features/keypoint.h"
#include "geometry/rigid3.h"
#include "scene/types.h"

namespace slamdb {

using Descriptor = std::array<uint8_t, kDescriptorBytes>;

// A frame's features: immutable once extracted, so a frame and the keyframe
// made from it (and every map snapshot holding that keyframe) share one copy.
struct FrameFeatures {
  std::vector<Keypoint> keypoints;
  std::vector<uint8_t> descriptors;  // keypoints.size() * kDescriptorBytes

  size_t size() const { return keypoints.size(); }
  const uint8_t* DescriptorOf(int keypoint_idx) const {
    return descriptors.data() + keypoint_idx * kDescriptorBytes;
  }
};

struct Keyframe {
  frame_t frame_id = kInvalidFrameId;
  double timestamp = 0;
  Rigid3d cam_from_world;
  std::shared_ptr<const FrameFeatures> features;
  // Per keypoint: the map point it observes, or kInvalidPoint3dId.
  std::vector<point3d_t> point_ids;
  bool from_recovery = false;

  Eigen::Vector3d Center() const {
    return cam_from_world.Inverse().translation;
  }
  const std::vector<Keypoint>& keypoints() const { return features->keypoints; }
  const uint8_t* DescriptorOf(int keypoint_idx) const {
    return features->DescriptorOf(keypoint_idx);
  }
  int NumTrackedPoints() const;
};

struct MapPoint {
  point3d_t id = kInvalidPoint3dId;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Descriptor descriptor{};
  // Keyframe id -> keypoint index in that keyframe.
  std::map<frame_t, int32_t> observations;
  // Mean viewing direction (unit) and the distance range in which the
  // point can be matched at some pyramid level (ORB-SLAM's scale invariance).
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double min_distance = 0;
  double max_distance = 0;
  // Tracking statistics for culling: frames in whose view the point was and
  // frames that matched it.
  int visible = 1;
  int found = 1;
  frame_t first_keyframe = kInvalidFrameId;
  PointOrigin origin = PointOrigin::kTracking;

  double FoundRatio() const {
    return visible > 0 ? static_cast<double>(found) / visible : 0.0;
  }
  // Sets min/max_distance from the point's distance to `ref`'s centre and
  // the pyramid level of `ref`'s keypoint `keypoint_idx` (ORB-SLAM).
  // `scale_factors[l]` = scale_factor^l; does nothing when it is empty.
  void SetDistanceRange(const Keyframe& ref, int keypoint_idx,
                        const std::vector<double>& scale_factors);
};

// A map merged into this one (ORB-SLAM3's MergeLocal): its keyframes and
// points now live here, moved by this_from_merged (x_this = s R x_merged +
// t). Holders of poses in the merged map's frame (the tracker, proposals in
// flight) carry them over with it.
struct MergedMap {
  map_t map_id = kInvalidMapId;
  frame_t frame_id = kInvalidFrameId;  // The keyframe that recognized this map.
  Sim3d this_from_merged;
};

class Map {
 public:
  explicit Map(map_t id) : id_(id) {}

  map_t id() const { return id_; }

  // Adds a keyframe. Its point_ids must be empty or name existing points;
  // observations listed there are registered in the points.
  void AddKeyframe(Keyframe keyframe);
  // Adds a point without observations; add them with AddObservation.
  void AddPoint(MapPoint point);

  // Links keypoint `keypoint_idx` of keyframe `frame_id` to `point_id`,
  // replacing whatever that keypoint observed before.
  void AddObservation(point3d_t point_id, frame_t frame_id,
                      int32_t keypoint_idx);
  void EraseObservation(point3d_t point_id, frame_t frame_id);
  // Removes the point and every observation of it.
  void ErasePoint(point3d_t point_id);
  // Removes the keyframe and its observations; points left with no
  // observation are erased too. Returns the erased point ids.
  std::vector<point3d_t> EraseKeyframe(frame_t frame_id);
  // Moves all observations of `from` to `into` (where the keyframe does not
  // observe `into` already) and erases `from`.
  void MergePoints(point3d_t from, point3d_t into);

  bool HasKeyframe(frame_t id) const { return keyframes_.count(id) > 0; }
  bool HasPoint(point3d_t id) const { return points_.count(id) > 0; }
  const Keyframe& keyframe(frame_t id) const;
  Keyframe& keyframe(frame_t id);
  const MapPoint& point(point3d_t id) const;
  MapPoint& point(point3d_t id);
  const std::unordered_map<frame_t, Keyframe>& keyframes() const {
    return keyframes_;
  }
  const std::unordered_map<point3d_t, MapPoint>& points() const {
    return points_;
  }
  size_t NumKeyframes() const { return keyframes_.size(); }
  size_t NumPoints() const { return points_.size(); }
  // Keyframe ids in increasing order.
  std::vector<frame_t> KeyframeIds() const;

  // Maps merged into this one, in merge order; a map merged into one that
  // was merged here later is listed with the composed transform.
  void AddMergedMap(const MergedMap& merged) { merged_maps_.push_back(merged); }
  const std::vector<MergedMap>& merged_maps() const { return merged_maps_; }
  // The entry of `map_id`, or null when it was not merged into this map.
  const MergedMap* FindMergedMap(map_t map_id) const;

  // Keyframes sharing at least `min_shared` points with `frame_id`, sorted by
  // the number shared (descending, ties by id). Excludes `frame_id` itself.
  // From the covisibility graph the map keeps up to date with every
  // observation change (ORB-SLAM's covisibility graph), so the cost is the
  // keyframe's number of neighbours, not its points' observations.
  std::vector<std::pair<frame_t, int>> Covisible(frame_t frame_id,
                                                 int min_shared = 1) const;
  // The same counted from the observations (for tests of the graph).
  std::vector<std::pair<frame_t, int>> CovisibleFromObservations(
      frame_t frame_id, int min_shared = 1) const;

  // Recomputes the representative descriptor (the observation descriptor
  // with the least median Hamming distance to the others, as ORB-SLAM).
  void UpdateDescriptor(point3d_t point_id);
  // Recomputes the mean viewing direction and the scale-invariance distance
  // range from the observations. `scale_factors[l]` = scale_factor^l.
  void UpdateNormalAndDepth(point3d_t point_id,
                            const std::vector<double>& scale_factors);

 private:
  // Adds `delta` to the shared-point count between `frame_id` and every
  // other keyframe observing `point` (called with `frame_id` just added to,
  // or just removed from, point.observations).
  void LinkCovisibility(const MapPoint& point, frame_t frame_id, int delta);
  void AddShared(frame_t a, frame_t b, int delta);

  map_t id_;
  std::unordered_map<frame_t, Keyframe> keyframes_;
  std::unordered_map<point3d_t, MapPoint> points_;
  // Keyframe -> keyframe -> points both observe (> 0; symmetric).
  std::unordered_map<frame_t, std::unordered_map<frame_t, int>> covisibility_;
  std::vector<MergedMap> merged_maps_;
};

// How far the camera of `frame_from_world` is from `reference`'s centre,
// as a share of the median depth (in that camera) of its matched points
// `point_ids` (kInvalidPoint3dId and points not in `map` skipped); infinity
// without a point in front. Tracking's keyframe decision
// (KeyframeDecisionInput::baseline_depth_ratio) and the recovery worker's
// keyframes use it.
double BaselineDepthRatio(const Map& map, const Rigid3d& frame_from_world,
                          const std::vector<point3d_t>& point_ids,
                          const Keyframe& reference);

// ORB-SLAM's KeyFrame::TrackedMapPoints(min_observations): the keyframe's
// points in `map` seen by at least `min_observations` keyframes, each point
// credited `extra_observations` more (1 for a keyframe proposed but not yet
// in the map, whose own observations are missing). Tracking's keyframe
// decision and the recovery worker's keyframes use it.
int CountTrackedPoints(const Map& map, const Keyframe& keyframe,
                       int min_observations, int extra_observations = 0);

}  // namespace slamdb
