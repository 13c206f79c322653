#include "mapping/mapping_context.h"

#include <algorithm>
#include <cmath>

#include "util/check.h"

namespace slamdb {

MappingContext MappingContext::Create(const Camera& camera,
                                      const std::vector<double>& scale_factors,
                                      int min_covisibility_weight) {
  THROW_CHECK_MSG(camera.Validate().empty(), camera.Validate());
  THROW_CHECK_GT(camera.width, 0);
  THROW_CHECK_GT(camera.height, 0);
  THROW_CHECK(!scale_factors.empty());
  THROW_CHECK_EQ(scale_factors[0], 1.0);
  for (size_t l = 1; l < scale_factors.size(); ++l) {
    THROW_CHECK_GT(scale_factors[l], scale_factors[l - 1]);
  }
  THROW_CHECK_GE(min_covisibility_weight, 1);

  MappingContext c;
  c.K = camera.K();
  c.scale_factors = scale_factors;
  c.level_sigma2.resize(scale_factors.size());
  for (size_t l = 0; l < scale_factors.size(); ++l) {
    c.level_sigma2[l] = scale_factors[l] * scale_factors[l];
  }
  c.scale_factor = scale_factors.size() > 1 ? scale_factors[1] : 1.2;
  c.min_covisibility_weight = min_covisibility_weight;

  const double w = camera.width, h = camera.height;
  if (!camera.HasDistortion()) {
    c.min_u = 0;
    c.max_u = w;
    c.min_v = 0;
    c.max_v = h;
  } else {
    // ORB-SLAM's ComputeImageBounds: the undistorted image corners.
    const Eigen::Vector2d tl = camera.ImageToUndistorted({0, 0});
    const Eigen::Vector2d tr = camera.ImageToUndistorted({w, 0});
    const Eigen::Vector2d bl = camera.ImageToUndistorted({0, h});
    const Eigen::Vector2d br = camera.ImageToUndistorted({w, h});
    c.min_u = std::min(tl.x(), bl.x());
    c.max_u = std::max(tr.x(), br.x());
    c.min_v = std::min(tl.y(), tr.y());
    c.max_v = std::max(bl.y(), br.y());
    // Distortion that cannot be inverted at the corners: keep the sensor box.
    if (!std::isfinite(c.min_u + c.max_u + c.min_v + c.max_v) ||
        c.min_u >= c.max_u || c.min_v >= c.max_v) {
      c.min_u = 0;
      c.max_u = w;
      c.min_v = 0;
      c.max_v = h;
    }
  }
  return c;
}

int MappingContext::ClampOctave(int octave) const {
  return std::clamp(octave, 0, NumLevels() - 1);
}

int MappingContext::PredictOctave(const MapPoint& point,
                                  double distance) const {
  if (distance <= 0 || point.max_distance <= 0 || scale_factor <= 1.0) {
    return 0;
  }
  const double ratio = point.max_distance / distance;
  const double level = std::ceil(std::log(ratio) / std::log(scale_factor));
  if (!(level > 0)) return 0;
  if (level >= NumLevels()) return NumLevels() - 1;
  return static_cast<int>(level);
}

std::optional<SearchWindow> SearchWindowOf(const MapPoint& point, const Eigen::Vector3d& xc,
                                           const Eigen::Vector3d& center,
                                           const MappingContext& context,
                                           double min_distance_slack, double max_distance_slack,
                                           double min_view_cos) {
  if (!(xc.z() > 0)) return std::nullopt;
  SearchWindow w;
  w.u = context.K(0, 0) * xc.x() / xc.z() + context.K(0, 2);
  w.v = context.K(1, 1) * xc.y() / xc.z() + context.K(1, 2);
  if (!context.InImage(w.u, w.v)) return std::nullopt;
  const Eigen::Vector3d ray = point.position - center;
  const double dist = ray.norm();
  if (dist < min_distance_slack * point.min_distance ||
      dist > max_distance_slack * point.max_distance) {
    return std::nullopt;
  }
  if (ray.dot(point.normal) < min_view_cos * dist) return std::nullopt;
  w.level = context.PredictOctave(point, dist);
  return w;
}

std::vector<frame_t> CovisibleKeyframes(const Map& map, frame_t frame_id,
                                        int max_count,
                                        const MappingContext& context) {
  const std::vector<std::pair<frame_t, int>> covisible =
      map.Covisible(frame_id, 1);
  std::vector<frame_t> out;
  for (const auto& [id, weight] : covisible) {
    if (weight < context.min_covisibility_weight) break;  // Sorted by weight.
    if (max_count > 0 && static_cast<int>(out.size()) >= max_count) break;
    out.push_back(id);
  }
  if (out.empty() && !covisible.empty()) out.push_back(covisible[0].first);
  return out;
}

std::optional<double> SceneMedianDepth(const Map& map, frame_t frame_id) {
  const Keyframe& kf = map.keyframe(frame_id);
  std::vector<double> depths;
  for (point3d_t pid : kf.point_ids) {
    if (pid == kInvalidPoint3dId) continue;
    depths.push_back((kf.cam_from_world * map.point(pid).position).z());
  }
  if (depths.empty()) return std::nullopt;
  const size_t mid = (depths.size() - 1) / 2;
  std::nth_element(depths.begin(), depths.begin() + mid, depths.end());
  return depths[mid];
}

Eigen::Vector2d PixelToNormalized(const Eigen::Matrix3d& K, double u,
                                  double v) {
  return {(u - K(0, 2)) / K(0, 0), (v - K(1, 2)) / K(1, 1)};
}

const KeypointGrid& KeypointGridCache::Get(const Keyframe& kf) {
  auto it = entries_.find(kf.frame_id);
  if (it == entries_.end() || it->second.features != kf.features) {
    Entry e{kf.features, KeypointGrid(kf.keypoints())};
    it = entries_.insert_or_assign(kf.frame_id, std::move(e)).first;
  }
  return it->second.grid;
}

}  // namespace slamdb
