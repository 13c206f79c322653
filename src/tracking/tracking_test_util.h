// Test-only helpers of the tracking tests: a synthetic world (a random 3-D
// point cloud, each point with a random ORB descriptor), frames rendered
// from it (projections with pixel noise, a few flipped descriptor bits, the
// octave from the distance, plus distractor keypoints), ground-truth maps,
// and a tiny map owner that applies the tracker's proposals. Not part of
// slamdb_tracking.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <unordered_map>
#include <variant>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "estimators/bundle_adjustment.h"
#include "features/orb_extractor.h"
#include "geometry/camera.h"
#include "geometry/rigid3.h"
#include "geometry/triangulation.h"
#include "scene/map.h"
#include "scene/map_proposal.h"
#include "tracking/tracker.h"

namespace slamdb {
namespace test {

inline Camera TestCamera() {
  Camera camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = camera.fy = 450;
  camera.cx = 320;
  camera.cy = 240;
  return camera;
}

inline std::vector<double> TestScaleFactors() {
  return PyramidScaleFactors(8, 1.2);
}

struct SyntheticWorld {
  std::vector<Eigen::Vector3d> points;
  std::vector<Descriptor> descriptors;
  std::vector<float> angles_deg;
  // A point at distance d is seen at octave floor(log(octave_distance / d) /
  // log 1.2), clamped to [0, 7]: closer points appear at coarser levels.
  std::vector<double> octave_distance;
};

inline Descriptor RandomDescriptor(std::mt19937_64* rng) {
  Descriptor d;
  for (auto& byte : d) byte = static_cast<uint8_t>((*rng)() & 0xff);
  return d;
}

// `num_points` points uniform in the box [-6, 6] x [-4, 4] x [4, 12].
inline SyntheticWorld MakeWorld(int num_points, uint64_t seed = 1) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(-6, 6), uy(-4, 4), uz(4, 12);
  std::uniform_real_distribution<double> angle(0, 360), od(4, 14);
  SyntheticWorld world;
  for (int i = 0; i < num_points; ++i) {
    world.points.emplace_back(ux(rng), uy(rng), uz(rng));
    world.descriptors.push_back(RandomDescriptor(&rng));
    world.angles_deg.push_back(static_cast<float>(angle(rng)));
    world.octave_distance.push_back(od(rng));
  }
  return world;
}

// A camera at `center` looking along +z, turned by `yaw_deg` about the y
// axis and `pitch_deg` about x.
inline Rigid3d LookingForward(const Eigen::Vector3d& center,
                              double yaw_deg = 0, double pitch_deg = 0) {
  const Eigen::Quaterniond world_from_cam =
      Eigen::Quaterniond(Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitY())) *
      Eigen::Quaterniond(Eigen::AngleAxisd(pitch_deg * M_PI / 180, Eigen::Vector3d::UnitX()));
  return Rigid3d(world_from_cam, center).Inverse();
}

struct RenderOptions {
  double pixel_sigma = 0.5;  // At octave 0; times 1.2^octave above.
  int max_flipped_bits = 6;
  int num_distractors = 150;
  double angle_noise_deg = 2;
};

struct SyntheticFrame {
  Frame frame;
  Rigid3d cam_from_world;
  // Per keypoint: the world point index, or -1 for a distractor.
  std::vector<int> point_of_keypoint;
};

inline void AppendKeypoint(const Keypoint& kp, const Descriptor& d,
                           FrameFeatures* features) {
  features->keypoints.push_back(kp);
  features->descriptors.insert(features->descriptors.end(), d.begin(), d.end());
}

// Shuffles the keypoints (so that their order tells nothing) and wraps
// them into a frame.
inline SyntheticFrame Finish(FrameFeatures features, std::vector<int> points,
                             frame_t id, double timestamp, std::mt19937_64* rng) {
  std::vector<int> order(features.keypoints.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::shuffle(order.begin(), order.end(), *rng);
  auto shuffled = std::make_shared<FrameFeatures>();
  SyntheticFrame out;
  for (int i : order) {
    shuffled->keypoints.push_back(features.keypoints[i]);
    const uint8_t* d = features.DescriptorOf(i);
    shuffled->descriptors.insert(shuffled->descriptors.end(), d,
                                 d + kDescriptorBytes);
    out.point_of_keypoint.push_back(points[i]);
  }
  out.frame.id = id;
  out.frame.timestamp = timestamp;
  out.frame.image_path = "frame_" + std::to_string(id) + ".png";
  out.frame.features = std::move(shuffled);
  return out;
}

inline SyntheticFrame RenderFrame(const SyntheticWorld& world,
                                  const Rigid3d& cam_from_world, frame_t id,
                                  double timestamp,
                                  const RenderOptions& options = RenderOptions(),
                                  uint64_t seed = 0) {
  const Camera camera = TestCamera();
  std::mt19937_64 rng(seed * 7919 + static_cast<uint64_t>(id) + 1);
  std::normal_distribution<double> noise(0, 1);
  std::uniform_int_distribution<int> flips(0, options.max_flipped_bits);
  std::uniform_int_distribution<int> bit(0, 8 * kDescriptorBytes - 1);
  FrameFeatures features;
  std::vector<int> points;
  const Eigen::Vector3d center = cam_from_world.Inverse().translation;
  for (size_t i = 0; i < world.points.size(); ++i) {
    const Eigen::Vector3d x = cam_from_world * world.points[i];
    if (x.z() <= 0.1) continue;
    const double distance = (world.points[i] - center).norm();
    const int octave = static_cast<int>(std::clamp(
        std::floor(std::log(world.octave_distance[i] / distance) / std::log(1.2)),
        0.0, 7.0));
    const double sigma = options.pixel_sigma * std::pow(1.2, octave);
    Keypoint kp;
    kp.u = static_cast<float>(camera.fx * x.x() / x.z() + camera.cx +
                              sigma * noise(rng));
    kp.v = static_cast<float>(camera.fy * x.y() / x.z() + camera.cy +
                              sigma * noise(rng));
    if (kp.u < 0 || kp.u >= camera.width || kp.v < 0 || kp.v >= camera.height) {
      continue;
    }
    kp.raw_u = kp.u;
    kp.raw_v = kp.v;
    kp.octave = octave;
    kp.angle_deg = static_cast<float>(std::fmod(
        world.angles_deg[i] + options.angle_noise_deg * noise(rng) + 360.0, 360.0));
    Descriptor d = world.descriptors[i];
    for (int f = flips(rng); f > 0; --f) {
      const int b = bit(rng);
      d[b / 8] ^= static_cast<uint8_t>(1u << (b % 8));
    }
    AppendKeypoint(kp, d, &features);
    points.push_back(static_cast<int>(i));
  }
  std::uniform_real_distribution<double> uu(0, camera.width), uv(0, camera.height);
  std::uniform_real_distribution<double> angle(0, 360);
  std::uniform_int_distribution<int> octave(0, 3);
  for (int k = 0; k < options.num_distractors; ++k) {
    Keypoint kp;
    kp.u = kp.raw_u = static_cast<float>(uu(rng));
    kp.v = kp.raw_v = static_cast<float>(uv(rng));
    kp.angle_deg = static_cast<float>(angle(rng));
    kp.octave = octave(rng);
    AppendKeypoint(kp, RandomDescriptor(&rng), &features);
    points.push_back(-1);
  }
  SyntheticFrame out = Finish(std::move(features), std::move(points), id,
                              timestamp, &rng);
  out.cam_from_world = cam_from_world;
  return out;
}

// Random keypoints and descriptors: a view of nothing the map knows.
inline SyntheticFrame GarbageFrame(frame_t id, double timestamp,
                                   int num_keypoints = 800) {
  RenderOptions options;
  options.num_distractors = num_keypoints;
  return RenderFrame(SyntheticWorld(), Rigid3d(), id, timestamp, options,
                     /*seed=*/12345);
}

inline Frame UnreadableFrame(frame_t id, double timestamp) {
  Frame frame;
  frame.id = id;
  frame.timestamp = timestamp;
  frame.image_path = "frame_" + std::to_string(id) + ".png";
  return frame;
}

// A map of the given frames as keyframes at their true poses, with the
// world points they see (at their true positions) as map points; point ids
// are world point indices.
inline Map GroundTruthMap(const SyntheticWorld& world,
                          const std::vector<SyntheticFrame>& frames,
                          map_t map_id = 0) {
  Map map(map_id);
  for (const SyntheticFrame& f : frames) {
    for (int p : f.point_of_keypoint) {
      if (p >= 0 && !map.HasPoint(p)) {
        MapPoint point;
        point.id = p;
        point.position = world.points[p];
        map.AddPoint(point);
      }
    }
  }
  for (const SyntheticFrame& f : frames) {
    Keyframe kf;
    kf.frame_id = f.frame.id;
    kf.timestamp = f.frame.timestamp;
    kf.cam_from_world = f.cam_from_world;
    kf.features = f.frame.features;
    for (int p : f.point_of_keypoint) kf.point_ids.push_back(p >= 0 ? p : kInvalidPoint3dId);
    map.AddKeyframe(kf);
  }
  std::vector<point3d_t> ids;
  for (const auto& [id, p] : map.points()) ids.push_back(id);
  for (point3d_t id : ids) {
    map.UpdateDescriptor(id);
    map.UpdateNormalAndDepth(id, TestScaleFactors());
  }
  return map;
}

// The map owner of the tests: applies the tracker's proposals as the mapping
// stage would. No culling, no bundle adjustment; new points only when
// EnableMapping was called.
class TestMapOwner {
 public:
  // From then on each new keyframe also gets points the way a local mapper
  // makes them, with ideal data association from the ground truth (per
  // frame id, the world point of each keypoint): a free keypoint seeing the
  // same world point as a keypoint of one of the last three keyframes joins
  // that keypoint's map point, or a new point is triangulated from the two
  // (map poses, keypoint positions). All pointers must outlive the owner.
  void EnableMapping(const std::map<frame_t, std::vector<int>>* ground_truth,
                     IdSource* ids) {
    ground_truth_ = ground_truth;
    ids_ = ids;
  }

  void Apply(const TrackOutput& out) {
    for (const MapProposal& proposal : out.proposals) {
      if (const auto* init = std::get_if<InitialMapProposal>(&proposal)) {
        map_ = std::make_shared<const Map>(init->map);
        ++num_maps;
        map_reasons.push_back(init->reason);
      } else if (const auto* kf = std::get_if<KeyframeProposal>(&proposal)) {
        auto map = std::make_shared<Map>(*map_);
        Keyframe keyframe = kf->keyframe;
        for (point3d_t& id : keyframe.point_ids) {
          if (id != kInvalidPoint3dId && !map->HasPoint(id)) id = kInvalidPoint3dId;
        }
        std::vector<point3d_t> seen;
        for (point3d_t id : keyframe.point_ids) {
          if (id != kInvalidPoint3dId) seen.push_back(id);
        }
        const frame_t kf_id = keyframe.frame_id;
        map->AddKeyframe(std::move(keyframe));
        if (ground_truth_ != nullptr) {
          Grow(kf_id, map.get(), &seen);
          LocalBundleAdjust(map.get());
          seen.clear();
          for (const auto& [id, point] : map->points()) seen.push_back(id);
        }
        for (point3d_t id : seen) {
          map->UpdateDescriptor(id);
          map->UpdateNormalAndDepth(id, TestScaleFactors());
        }
        map_ = std::move(map);
        ++num_keyframes;
      } else if (const auto* stats = std::get_if<PointStatsProposal>(&proposal)) {
        auto map = std::make_shared<Map>(*map_);
        for (point3d_t id : stats->visible) {
          if (map->HasPoint(id)) ++map->point(id).visible;
        }
        for (point3d_t id : stats->found) {
          if (map->HasPoint(id)) ++map->point(id).found;
        }
        map_ = std::move(map);
        ++num_stats;
      }
    }
  }
  const MapSnapshot& Snapshot() const { return map_; }
  int num_points_created = 0;

  // As a map merge does (mapping/map_merge.h): the map becomes map
  // `new_id`, moved by `new_from_old`, which records the merge.
  void MergeInto(map_t new_id, const Sim3d& new_from_old, frame_t frame) {
    auto moved = std::make_shared<Map>(new_id);
    for (const auto& [id, point] : map_->points()) {
      MapPoint p = point;
      p.observations.clear();
      p.position = new_from_old * p.position;
      moved->AddPoint(std::move(p));
    }
    for (frame_t id : map_->KeyframeIds()) {
      Keyframe kf = map_->keyframe(id);
      kf.cam_from_world = MovePose(kf.cam_from_world, new_from_old);
      moved->AddKeyframe(std::move(kf));
    }
    for (const auto& [id, point] : moved->points()) {
      moved->UpdateNormalAndDepth(id, TestScaleFactors());
    }
    moved->AddMergedMap({map_->id(), frame, new_from_old});
    map_ = std::move(moved);
  }

  int num_maps = 0;
  int num_keyframes = 0;  // Keyframe proposals applied.
  int num_stats = 0;
  std::vector<MapReason> map_reasons;

 private:
  void Grow(frame_t kf_id, Map* map, std::vector<point3d_t>* touched) {
    if (!ground_truth_->count(kf_id)) return;
    const std::vector<int>& gt = ground_truth_->at(kf_id);
    const Camera camera = TestCamera();
    const Eigen::Vector2d focal(camera.fx, camera.fy);
    TriangulationOptions options;
    options.max_reproj_error_px = 4;
    options.min_parallax_deg = 2;
    std::vector<frame_t> ids = map->KeyframeIds();
    std::reverse(ids.begin(), ids.end());
    int neighbors = 0;
    for (frame_t nb : ids) {
      if (nb >= kf_id || !ground_truth_->count(nb)) continue;
      if (++neighbors > 3) break;
      std::unordered_map<int, int> keypoint_of_world;
      const std::vector<int>& gt_nb = ground_truth_->at(nb);
      for (size_t j = 0; j < gt_nb.size(); ++j) {
        if (gt_nb[j] >= 0) keypoint_of_world[gt_nb[j]] = static_cast<int>(j);
      }
      for (size_t i = 0; i < gt.size(); ++i) {
        const Keyframe& kf = map->keyframe(kf_id);
        const Keyframe& other = map->keyframe(nb);
        if (gt[i] < 0 || kf.point_ids[i] != kInvalidPoint3dId) continue;
        auto it = keypoint_of_world.find(gt[i]);
        if (it == keypoint_of_world.end()) continue;
        const int j = it->second;
        const point3d_t existing = other.point_ids[j];
        if (existing != kInvalidPoint3dId) {
          // Fused only where it reprojects (ORB-SLAM's Fuse checks too).
          const Eigen::Vector3d xc = kf.cam_from_world * map->point(existing).position;
          const Keypoint& kp = kf.keypoints()[i];
          const double du = camera.fx * xc.x() / xc.z() + camera.cx - kp.u;
          const double dv = camera.fy * xc.y() / xc.z() + camera.cy - kp.v;
          if (xc.z() > 0 && du * du + dv * dv < 5.991 * std::pow(1.2, 2 * kp.octave) &&
              !map->point(existing).observations.count(kf_id)) {
            map->AddObservation(existing, kf_id, static_cast<int32_t>(i));
            touched->push_back(existing);
          }
          continue;
        }
        const Keypoint& a = other.keypoints()[j];
        const Keypoint& b = kf.keypoints()[i];
        const std::optional<Eigen::Vector3d> x = TriangulatePointChecked(
            other.cam_from_world, kf.cam_from_world,
            camera.UndistortedToNormalized({a.u, a.v}),
            camera.UndistortedToNormalized({b.u, b.v}), focal, focal, options);
        if (!x) continue;
        MapPoint point;
        point.id = ids_->NewPointId();
        point.position = *x;
        point.first_keyframe = nb;
        map->AddPoint(point);
        map->AddObservation(point.id, nb, j);
        map->AddObservation(point.id, kf_id, static_cast<int32_t>(i));
        touched->push_back(point.id);
        ++num_points_created;
      }
    }
  }

  // ORB-SLAM's local BA, small: the last kLocal keyframes and their points
  // free, the other keyframes seeing those points fixed, and the two first
  // keyframes always fixed (they hold the gauge and the scale). Outlier
  // observations are erased, points left with one observation too.
  void LocalBundleAdjust(Map* map) {
    constexpr int kLocal = 4;
    const std::vector<frame_t> ids = map->KeyframeIds();
    if (ids.size() < 3) return;
    BundleAdjustmentProblem problem;
    std::vector<frame_t> local;
    for (size_t k = ids.size(); k-- > 2 && local.size() < kLocal;) {
      local.push_back(ids[k]);
    }
    for (frame_t kf : local) {
      for (point3d_t id : map->keyframe(kf).point_ids) {
        if (id != kInvalidPoint3dId) problem.points[id] = map->point(id).position;
      }
    }
    std::vector<point3d_t> point_ids;
    for (const auto& [id, x] : problem.points) point_ids.push_back(id);
    std::sort(point_ids.begin(), point_ids.end());
    for (point3d_t id : point_ids) {
      for (const auto& [kf, kp] : map->point(id).observations) {
        const Keypoint& k = map->keyframe(kf).keypoints()[kp];
        problem.observations.push_back({kf, id, Eigen::Vector2d(k.u, k.v), k.octave});
        if (!problem.poses.count(kf)) {
          problem.poses[kf] = map->keyframe(kf).cam_from_world;
          if (std::find(local.begin(), local.end(), kf) == local.end()) {
            problem.fixed_pose_ids.insert(kf);
          }
        }
      }
    }
    BundleAdjustmentOptions options;
    options.max_iterations = 5;
    const BundleAdjustmentResult result = BundleAdjust(problem, TestCamera().K(), options);
    if (!result.success) return;
    for (const auto& [kf, pose] : result.poses) map->keyframe(kf).cam_from_world = pose;
    for (const auto& [id, x] : result.points) map->point(id).position = x;
    for (size_t o : result.outlier_observations) {
      const BundleAdjustmentObservation& obs = problem.observations[o];
      if (!map->HasPoint(obs.point_id)) continue;
      map->EraseObservation(obs.point_id, obs.pose_id);
      if (map->point(obs.point_id).observations.size() < 2) map->ErasePoint(obs.point_id);
    }
  }

  MapSnapshot map_;
  const std::map<frame_t, std::vector<int>>* ground_truth_ = nullptr;
  IdSource* ids_ = nullptr;
};

// Runs frames through a tracker and an owner, sequentially.
inline std::vector<TrackOutput> RunSequence(Tracker* tracker, TestMapOwner* owner,
                                            const std::vector<Frame>& frames) {
  std::vector<TrackOutput> outputs;
  for (const Frame& frame : frames) {
    outputs.push_back(tracker->Track(frame, owner->Snapshot(), true));
    owner->Apply(outputs.back());
  }
  return outputs;
}

}  // namespace test
}  // namespace slamdb
