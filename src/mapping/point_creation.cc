#include "mapping/point_creation.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <set>

#include "geometry/triangulation.h"
#include "util/check.h"

namespace slamdb {
namespace {

// Squared pixel distance between the projection of `x` and a keypoint, or
// nullopt when `x` is not in front of the camera.
std::optional<double> SquaredReprojectionError(const Keyframe& kf,
                                               const Keypoint& kp,
                                               const Eigen::Vector3d& x,
                                               const Eigen::Matrix3d& K) {
  const Eigen::Vector3d xc = kf.cam_from_world * x;
  if (!(xc.z() > 0)) return std::nullopt;
  const double u = K(0, 0) * xc.x() / xc.z() + K(0, 2);
  const double v = K(1, 1) * xc.y() / xc.z() + K(1, 2);
  const double du = u - kp.u, dv = v - kp.v;
  return du * du + dv * dv;
}

}  // namespace

bool PointCreationOptions::Check() const {
  return num_neighbors >= 1 && num_temporal_neighbors >= 0 && temporal_min_keypoints >= 0 &&
         min_baseline_depth_ratio >= 0 &&
         min_depth_share >= 0 && min_depth_share < 1 &&
         max_parallax_cos > 0 && max_parallax_cos <= 1 &&
         reprojection_chi2 > 0 && scale_consistency_factor >= 1 &&
         search.Check();
}

std::optional<Eigen::Vector3d> TriangulateKeypointPair(
    const Keyframe& kf1, int idx1, const Keyframe& kf2, int idx2,
    const MappingContext& context, const PointCreationOptions& options) {
  const Keypoint& kp1 = kf1.keypoints()[idx1];
  const Keypoint& kp2 = kf2.keypoints()[idx2];
  const Eigen::Vector2d xn1 = PixelToNormalized(context.K, kp1.u, kp1.v);
  const Eigen::Vector2d xn2 = PixelToNormalized(context.K, kp2.u, kp2.v);

  // Parallax of the two rays, in the world frame.
  const Eigen::Vector3d ray1 =
      kf1.cam_from_world.rotation.conjugate() * xn1.homogeneous();
  const Eigen::Vector3d ray2 =
      kf2.cam_from_world.rotation.conjugate() * xn2.homogeneous();
  const double cos_parallax = ray1.dot(ray2) / (ray1.norm() * ray2.norm());
  if (!(cos_parallax > 0 && cos_parallax < options.max_parallax_cos)) {
    return std::nullopt;
  }

  const std::optional<Eigen::Vector3d> x = TriangulatePoint(
      kf1.cam_from_world, kf2.cam_from_world, xn1, xn2);
  if (!x) return std::nullopt;

  // In front of both cameras, and reprojecting onto both keypoints.
  const std::optional<double> e1 =
      SquaredReprojectionError(kf1, kp1, *x, context.K);
  if (!e1 || *e1 > options.reprojection_chi2 * context.Sigma2Of(kp1.octave)) {
    return std::nullopt;
  }
  const std::optional<double> e2 =
      SquaredReprojectionError(kf2, kp2, *x, context.K);
  if (!e2 || *e2 > options.reprojection_chi2 * context.Sigma2Of(kp2.octave)) {
    return std::nullopt;
  }

  // Scale consistency: a point seen at distances d1, d2 should be detected
  // at octaves whose scales have about the ratio d1 / d2.
  const double dist1 = (*x - kf1.Center()).norm();
  const double dist2 = (*x - kf2.Center()).norm();
  if (!(dist1 > 0) || !(dist2 > 0)) return std::nullopt;
  const double ratio_dist = dist2 / dist1;
  const double ratio_octave =
      context.ScaleOf(kp1.octave) / context.ScaleOf(kp2.octave);
  const double factor = options.scale_consistency_factor * context.scale_factor;
  if (ratio_dist * factor < ratio_octave || ratio_dist > ratio_octave * factor) {
    return std::nullopt;
  }
  return x;
}

std::vector<frame_t> TriangulationNeighbors(const Map& map, frame_t keyframe_id,
                                            const MappingContext& context,
                                            const PointCreationOptions& options) {
  std::vector<frame_t> neighbors =
      CovisibleKeyframes(map, keyframe_id, options.num_neighbors, context);
  const auto full = [&](frame_t id) {
    return static_cast<int>(map.keyframe(id).keypoints().size()) >=
           options.temporal_min_keypoints;
  };
  if (options.num_temporal_neighbors == 0 || !full(keyframe_id)) return neighbors;
  const std::set<frame_t> covisible(neighbors.begin(), neighbors.end());
  const std::vector<frame_t> ids = map.KeyframeIds();  // increasing
  // Walk outward from keyframe_id's place in the id order.
  auto after = std::upper_bound(ids.begin(), ids.end(), keyframe_id);
  auto before = std::lower_bound(ids.begin(), ids.end(), keyframe_id);
  int added = 0;
  // As ORB-SLAM3 (inertial): only while the list is shorter than
  // num_neighbors, so a keyframe with enough covisible ones pairs with those.
  while (added < options.num_temporal_neighbors &&
         static_cast<int>(neighbors.size()) < options.num_neighbors &&
         (before != ids.begin() || after != ids.end())) {
    const bool take_before =
        before != ids.begin() &&
        (after == ids.end() ||
         keyframe_id - *std::prev(before) <= *after - keyframe_id);
    const frame_t id = take_before ? *--before : *after++;
    if (covisible.count(id) > 0 || !full(id)) continue;
    neighbors.push_back(id);
    ++added;
  }
  return neighbors;
}

std::vector<point3d_t> CreateNewMapPoints(frame_t keyframe_id,
                                          const MappingContext& context,
                                          const PointCreationOptions& options,
                                          IdSource* ids, MapEditor* editor) {
  THROW_CHECK(options.Check());
  THROW_CHECK(ids != nullptr && editor != nullptr);
  const Map& map = editor->map();
  std::vector<point3d_t> created;
  const std::vector<frame_t> neighbors =
      TriangulationNeighbors(map, keyframe_id, context, options);
  // The new keyframe's median depth before any of its new points.
  const double min_depth1 =
      options.min_depth_share > 0
          ? options.min_depth_share * SceneMedianDepth(map, keyframe_id).value_or(0.0)
          : 0.0;
  for (frame_t other_id : neighbors) {
    const Keyframe& kf1 = map.keyframe(keyframe_id);
    const Keyframe& kf2 = map.keyframe(other_id);
    const double baseline = (kf2.Center() - kf1.Center()).norm();
    const std::optional<double> median_depth = SceneMedianDepth(map, other_id);
    if (!median_depth || !(*median_depth > 0) ||
        baseline / *median_depth < options.min_baseline_depth_ratio) {
      continue;
    }
    const double min_depth2 = options.min_depth_share * *median_depth;
    const std::vector<KeypointPair> pairs =
        SearchForTriangulation(kf1, kf2, context, options.search);
    for (const KeypointPair& pair : pairs) {
      const std::optional<Eigen::Vector3d> x = TriangulateKeypointPair(
          kf1, pair.idx1, kf2, pair.idx2, context, options);
      if (!x) continue;
      if ((kf1.cam_from_world * *x).z() < min_depth1 ||
          (kf2.cam_from_world * *x).z() < min_depth2) {
        continue;
      }
      MapPoint point;
      point.id = ids->NewPointId();
      point.position = *x;
      point.first_keyframe = keyframe_id;
      point.origin =
          kf1.from_recovery ? PointOrigin::kRecovery : PointOrigin::kTracking;
      const point3d_t pid = point.id;
      editor->AddPoint(std::move(point));
      editor->AddObservation(pid, keyframe_id, pair.idx1);
      editor->AddObservation(pid, other_id, pair.idx2);
      editor->UpdateDescriptor(pid);
      editor->UpdateNormalAndDepth(pid);
      created.push_back(pid);
    }
  }
  return created;
}

}  // namespace slamdb
