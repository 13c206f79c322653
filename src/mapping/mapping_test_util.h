// Test-only helpers of the mapping tests: a synthetic world of 3-D points
// with ORB-like descriptors, keyframes made by projecting it (pixel noise, a
// few flipped descriptor bits, octave from distance, distractor keypoints
// and decoys), and a "perfect tracker" that turns a synthetic keyframe into
// a KeyframeProposal. Not part of slamdb_mapping.
#pragma once

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <tuple>
#include <unordered_map>
#include <vector>

#include <Eigen/Geometry>

#include "features/orb_extractor.h"
#include "geometry/camera.h"
#include "scene/map.h"
#include "scene/map_proposal.h"

namespace slamdb {
namespace test {

struct WorldOptions {
  int num_points = 900;
  // The points fill this box (world frame; cameras look along +z).
  Eigen::Vector3d box_min = Eigen::Vector3d(-3.5, -2.0, 4.0);
  Eigen::Vector3d box_max = Eigen::Vector3d(6.0, 2.0, 8.0);
  uint64_t seed = 7;
};

struct SyntheticWorld {
  Camera camera;
  std::vector<double> scale_factors;
  std::vector<Eigen::Vector3d> points;
  std::vector<Descriptor> descriptors;
  std::vector<float> angles_deg;
  // Octave at which point i is seen from distance reference_distance[i].
  std::vector<int> base_octave;
  std::vector<double> reference_distance;
};

inline SyntheticWorld MakeWorld(const WorldOptions& options = WorldOptions()) {
  SyntheticWorld w;
  w.camera.width = 640;
  w.camera.height = 480;
  w.camera.fx = w.camera.fy = 500;
  w.camera.cx = 320;
  w.camera.cy = 240;
  w.scale_factors = PyramidScaleFactors(8, 1.2);
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<int> octave(0, 3);
  for (int i = 0; i < options.num_points; ++i) {
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) {
      p[k] = options.box_min[k] +
             unit(rng) * (options.box_max[k] - options.box_min[k]);
    }
    w.points.push_back(p);
    Descriptor d;
    for (auto& b : d) b = static_cast<uint8_t>(byte(rng));
    w.descriptors.push_back(d);
    w.angles_deg.push_back(static_cast<float>(unit(rng) * 360.0));
    w.base_octave.push_back(octave(rng));
    w.reference_distance.push_back(p.norm());
  }
  return w;
}

// Camera i of a path along +x, looking along +z with a slight yaw wobble.
inline Rigid3d PathPose(int i, double step = 0.25) {
  const Eigen::Vector3d center(step * i, 0.05 * std::sin(0.7 * i), 0.0);
  const Eigen::Quaterniond world_from_cam(
      Eigen::AngleAxisd(0.02 * std::cos(0.9 * i), Eigen::Vector3d::UnitY()));
  const Rigid3d world_from_cam_pose(world_from_cam, center);
  return world_from_cam_pose.Inverse();
}

struct KeyframeOptions {
  double noise_px = 0.5;       // Sigma at octave 0 (scaled by the octave).
  int max_flipped_bits = 6;    // Per observation, 0..max bits flipped.
  int num_distractors = 150;   // Random positions and descriptors.
  int num_decoys = 40;         // A visible point's descriptor elsewhere.
  double angle_noise_deg = 2.0;
  uint64_t seed = 1;
};

struct SyntheticKeyframe {
  Keyframe keyframe;  // Features filled, point_ids all unset.
  // Per keypoint: the world point it observes, -1 for distractors/decoys.
  std::vector<int> truth;
  // Per keypoint: the world point whose descriptor a decoy copies, else -1.
  std::vector<int> decoy_of;
  Rigid3d true_cam_from_world;
};

inline int OctaveAt(const SyntheticWorld& w, int i, double distance) {
  const double shift = std::log(w.reference_distance[i] / distance) /
                       std::log(w.scale_factors[1]);
  return std::clamp(static_cast<int>(std::lround(w.base_octave[i] + shift)), 0,
                    static_cast<int>(w.scale_factors.size()) - 1);
}

inline SyntheticKeyframe MakeKeyframe(const SyntheticWorld& w, frame_t id,
                                      const Rigid3d& cam_from_world,
                                      const KeyframeOptions& options =
                                          KeyframeOptions()) {
  std::mt19937_64 rng(options.seed * 1000003u + static_cast<uint64_t>(id));
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<int> bit(0, 8 * kDescriptorBytes - 1);
  std::uniform_int_distribution<int> flips(0, options.max_flipped_bits);

  struct Entry {
    Keypoint kp;
    Descriptor d;
    int truth;
    int decoy_of;
  };
  std::vector<Entry> entries;
  auto flip = [&](Descriptor d) {
    const int n = flips(rng);
    for (int k = 0; k < n; ++k) {
      const int b = bit(rng);
      d[b / 8] ^= static_cast<uint8_t>(1u << (b % 8));
    }
    return d;
  };
  const Eigen::Vector3d center = cam_from_world.Inverse().translation;
  std::vector<int> visible;
  for (size_t i = 0; i < w.points.size(); ++i) {
    const Eigen::Vector3d xc = cam_from_world * w.points[i];
    if (xc.z() < 0.1) continue;
    const int octave = OctaveAt(w, static_cast<int>(i),
                                (w.points[i] - center).norm());
    const double sigma = options.noise_px * w.scale_factors[octave];
    const double u = w.camera.fx * xc.x() / xc.z() + w.camera.cx +
                     sigma * gauss(rng);
    const double v = w.camera.fy * xc.y() / xc.z() + w.camera.cy +
                     sigma * gauss(rng);
    if (u < 5 || v < 5 || u >= w.camera.width - 5 || v >= w.camera.height - 5) {
      continue;
    }
    Entry e;
    e.kp.u = e.kp.raw_u = static_cast<float>(u);
    e.kp.v = e.kp.raw_v = static_cast<float>(v);
    float angle = w.angles_deg[i] +
                  static_cast<float>(options.angle_noise_deg * gauss(rng));
    angle = std::fmod(angle + 360.f, 360.f);
    e.kp.angle_deg = angle;
    e.kp.octave = octave;
    e.d = flip(w.descriptors[i]);
    e.truth = static_cast<int>(i);
    e.decoy_of = -1;
    entries.push_back(e);
    visible.push_back(static_cast<int>(i));
  }
  auto random_keypoint = [&]() {
    Keypoint kp;
    kp.u = kp.raw_u = static_cast<float>(5 + unit(rng) * (w.camera.width - 10));
    kp.v = kp.raw_v = static_cast<float>(5 + unit(rng) * (w.camera.height - 10));
    kp.angle_deg = static_cast<float>(unit(rng) * 360.0);
    kp.octave = static_cast<int>(unit(rng) * 4);
    return kp;
  };
  for (int k = 0; k < options.num_distractors; ++k) {
    Entry e;
    e.kp = random_keypoint();
    for (auto& b : e.d) b = static_cast<uint8_t>(byte(rng));
    e.truth = -1;
    e.decoy_of = -1;
    entries.push_back(e);
  }
  for (int k = 0; k < options.num_decoys && !visible.empty(); ++k) {
    const int of = visible[static_cast<size_t>(unit(rng) * visible.size()) %
                           visible.size()];
    Entry e;
    e.kp = random_keypoint();
    e.kp.angle_deg = w.angles_deg[of];
    e.d = flip(w.descriptors[of]);
    e.truth = -1;
    e.decoy_of = of;
    entries.push_back(e);
  }
  std::shuffle(entries.begin(), entries.end(), rng);

  SyntheticKeyframe out;
  auto features = std::make_shared<FrameFeatures>();
  for (const Entry& e : entries) {
    features->keypoints.push_back(e.kp);
    features->descriptors.insert(features->descriptors.end(), e.d.begin(),
                                 e.d.end());
    out.truth.push_back(e.truth);
    out.decoy_of.push_back(e.decoy_of);
  }
  out.keyframe.frame_id = id;
  out.keyframe.timestamp = 0.1 * static_cast<double>(id);
  out.keyframe.cam_from_world = cam_from_world;
  out.keyframe.features = features;
  out.keyframe.point_ids.assign(entries.size(), kInvalidPoint3dId);
  out.true_cam_from_world = cam_from_world;
  return out;
}

// Keyframes and the truth of every keypoint, by frame id: what a test needs
// to label the points of a map.
class Truth {
 public:
  void Add(const SyntheticKeyframe& kf) {
    truth_[kf.keyframe.frame_id] = kf.truth;
  }
  int LabelOf(frame_t frame_id, int keypoint_idx) const {
    return truth_.at(frame_id).at(keypoint_idx);
  }
  // The world point a map point observes: the common label of all its
  // observations; -1 if any observation is a distractor or labels disagree.
  int LabelOf(const MapPoint& p) const {
    int label = -2;
    for (const auto& [frame_id, kp] : p.observations) {
      const int l = LabelOf(frame_id, kp);
      if (l < 0 || (label != -2 && l != label)) return -1;
      label = l;
    }
    return label == -2 ? -1 : label;
  }
  // World point label -> map point id, for points with a consistent label
  // (the lowest id when a label has several points).
  std::map<int, point3d_t> LabelToPoint(const Map& map) const {
    std::map<int, point3d_t> out;
    for (const auto& [pid, p] : map.points()) {
      const int l = LabelOf(p);
      if (l < 0) continue;
      auto it = out.find(l);
      if (it == out.end() || pid < it->second) out[l] = pid;
    }
    return out;
  }

 private:
  std::unordered_map<frame_t, std::vector<int>> truth_;
};

// A keyframe as a perfect tracker would propose it: point_ids set where the
// keypoint observes a world point that the map has.
inline KeyframeProposal ProposeKeyframe(const SyntheticKeyframe& kf,
                                        const Map& map, const Truth& truth) {
  const std::map<int, point3d_t> label_to_point = truth.LabelToPoint(map);
  KeyframeProposal p;
  p.map_id = map.id();
  p.keyframe = kf.keyframe;
  p.keyframe.point_ids.assign(kf.truth.size(), kInvalidPoint3dId);
  for (size_t i = 0; i < kf.truth.size(); ++i) {
    if (kf.truth[i] < 0) continue;
    auto it = label_to_point.find(kf.truth[i]);
    if (it != label_to_point.end()) p.keyframe.point_ids[i] = it->second;
  }
  return p;
}

// A map of the given synthetic keyframes (true poses) and the world points
// `labels` at their true positions, observed wherever a keyframe sees them.
// Point ids come from `ids`. Normals and descriptors are computed.
inline Map MakeMapWithPoints(map_t map_id,
                             const std::vector<const SyntheticKeyframe*>& kfs,
                             const SyntheticWorld& w,
                             const std::vector<int>& labels, IdSource* ids) {
  Map map(map_id);
  for (const SyntheticKeyframe* kf : kfs) map.AddKeyframe(kf->keyframe);
  for (int label : labels) {
    MapPoint p;
    p.id = ids->NewPointId();
    p.position = w.points[label];
    p.first_keyframe = kfs.front()->keyframe.frame_id;
    const point3d_t pid = p.id;
    map.AddPoint(p);
    for (const SyntheticKeyframe* kf : kfs) {
      for (size_t i = 0; i < kf->truth.size(); ++i) {
        if (kf->truth[i] == label) {
          map.AddObservation(pid, kf->keyframe.frame_id, static_cast<int>(i));
        }
      }
    }
    if (map.point(pid).observations.empty()) {
      map.ErasePoint(pid);
      continue;
    }
    map.UpdateDescriptor(pid);
    map.UpdateNormalAndDepth(pid, w.scale_factors);
  }
  return map;
}

// World point labels with at least `min_count` keypoints among `kfs`,
// ascending.
inline std::vector<int> LabelsSeenAtLeast(const std::vector<SyntheticKeyframe>& kfs,
                                          int min_count) {
  std::map<int, int> count;
  for (const SyntheticKeyframe& kf : kfs) {
    for (int t : kf.truth) count[t] += t >= 0;
  }
  std::vector<int> out;
  for (const auto& [t, n] : count) {
    if (n >= min_count) out.push_back(t);
  }
  return out;
}

// World point labels seen by every one of `kfs`.
inline std::vector<int> CommonLabels(
    const std::vector<const SyntheticKeyframe*>& kfs) {
  std::map<int, int> count;
  for (const SyntheticKeyframe* kf : kfs) {
    std::set<int> seen;
    for (int t : kf->truth) {
      if (t >= 0 && seen.insert(t).second) ++count[t];
    }
  }
  std::vector<int> out;
  for (const auto& [t, n] : count) {
    if (n == static_cast<int>(kfs.size())) out.push_back(t);
  }
  return out;
}

// The database's view of a map rebuilt from deltas alone: point records and
// observations keyed by (point, keyframe).
struct RecordSet {
  std::map<point3d_t, MapPointRecord> points;
  std::map<std::pair<point3d_t, frame_t>, int32_t> observations;
  std::set<frame_t> keyframes;
  std::map<frame_t, Rigid3d> poses;

  // In the app's order (points and added observations first); the lists of
  // a delta are disjoint, so the order must not matter.
  void Apply(const MapDelta& d) {
    for (const MapPointRecord& r : d.upserted_points) points[r.point_id] = r;
    for (const Observation& o : d.added_observations) {
      observations[{o.point_id, o.frame_id}] = o.keypoint_idx;
    }
    for (const auto& [pid, fid] : d.erased_observations) {
      observations.erase({pid, fid});
    }
    for (point3d_t pid : d.culled_points) points.erase(pid);
    for (frame_t f : d.new_keyframes) keyframes.insert(f);
    for (frame_t f : d.erased_keyframes) {
      keyframes.erase(f);
      poses.erase(f);
    }
    for (const auto& [f, pose] : d.keyframe_poses) poses[f] = pose;
  }
};

}  // namespace test
}  // namespace slamdb
