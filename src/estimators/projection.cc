#include "estimators/projection.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "util/check.h"

namespace slamdb {
namespace {

// Whether `un` is a true undistortion of image pixel `px`: it maps back to
// px, and the distortion is not folded over there (a polynomial that turns
// back near the border has spurious roots; the undistortion may find one).
bool IsValidUndistortion(const Camera& camera, const Eigen::Vector2d& px,
                         const Eigen::Vector2d& un) {
  if (!un.allFinite()) return false;
  const Eigen::Vector2d n = camera.UndistortedToNormalized(un);
  if ((camera.NormalizedToImage(n) - px).norm() > 0.5) return false;
  const double h = 1e-6;
  Eigen::Matrix2d J;
  J.col(0) = (camera.Distort(n + Eigen::Vector2d(h, 0)) -
              camera.Distort(n - Eigen::Vector2d(h, 0))) / (2 * h);
  J.col(1) = (camera.Distort(n + Eigen::Vector2d(0, h)) -
              camera.Distort(n - Eigen::Vector2d(0, h))) / (2 * h);
  return J.determinant() > 0 && J(0, 0) > 0 && J(1, 1) > 0;
}

}  // namespace

TrackingCamera::TrackingCamera(const Camera& camera,
                               const std::vector<double>& scale_factors)
    : K_(camera.K()), scale_factors_(scale_factors) {
  THROW_CHECK_MSG(camera.Validate().empty(), camera.Validate());
  THROW_CHECK(!scale_factors.empty());
  THROW_CHECK_EQ(scale_factors[0], 1.0);
  scale_factor_ = scale_factors.size() > 1 ? scale_factors[1] : 1.0;
  THROW_CHECK_GE(scale_factor_, 1.0);
  log_scale_factor_ = std::log(scale_factor_);
  if (!camera.HasDistortion()) {
    max_u_ = camera.width;
    max_v_ = camera.height;
    return;
  }
  // The bounding box of the undistorted image border (ORB-SLAM undistorts
  // the corners only; the edge midpoints matter under barrel distortion).
  constexpr int kSamplesPerEdge = 16;
  min_u_ = min_v_ = std::numeric_limits<double>::max();
  max_u_ = max_v_ = std::numeric_limits<double>::lowest();
  const double w = camera.width, h = camera.height;
  for (int i = 0; i <= kSamplesPerEdge; ++i) {
    const double s = static_cast<double>(i) / kSamplesPerEdge;
    for (const Eigen::Vector2d& px :
         {Eigen::Vector2d(s * w, 0), Eigen::Vector2d(s * w, h),
          Eigen::Vector2d(0, s * h), Eigen::Vector2d(w, s * h)}) {
      const Eigen::Vector2d un = camera.ImageToUndistorted(px);
      if (!IsValidUndistortion(camera, px, un)) continue;
      min_u_ = std::min(min_u_, un.x());
      max_u_ = std::max(max_u_, un.x());
      min_v_ = std::min(min_v_, un.y());
      max_v_ = std::max(max_v_, un.y());
    }
  }
  THROW_CHECK_LT(min_u_, max_u_);
  THROW_CHECK_LT(min_v_, max_v_);
}

bool TrackingCamera::Project(const Rigid3d& cam_from_world,
                             const Eigen::Vector3d& point3d,
                             Eigen::Vector2d* uv, double* depth) const {
  const Eigen::Vector3d x = cam_from_world * point3d;
  *depth = x.z();
  if (!(x.z() > 0)) return false;
  *uv = Eigen::Vector2d(K_(0, 0) * x.x() / x.z() + K_(0, 2),
                        K_(1, 1) * x.y() / x.z() + K_(1, 2));
  return true;
}

int TrackingCamera::PredictOctave(double max_distance, double distance) const {
  if (!(max_distance > 0) || !(distance > 0) || log_scale_factor_ <= 0) {
    return 0;
  }
  const double level =
      std::ceil(std::log(max_distance / distance) / log_scale_factor_);
  return static_cast<int>(std::clamp(level, 0.0, NumLevels() - 1.0));
}

bool VisibilityOptions::Check() const {
  return min_view_cos >= -1 && min_view_cos <= 1 && min_distance_factor > 0 &&
         max_distance_factor >= 1;
}

std::optional<PointInView> ProjectIfVisible(const MapPoint& point,
                                            const Rigid3d& cam_from_world,
                                            const Eigen::Vector3d& camera_center,
                                            const TrackingCamera& camera,
                                            const VisibilityOptions& options) {
  PointInView view;
  if (!camera.Project(cam_from_world, point.position, &view.uv, &view.depth)) {
    return std::nullopt;
  }
  if (!camera.InImage(view.uv.x(), view.uv.y())) return std::nullopt;
  const Eigen::Vector3d ray = point.position - camera_center;
  const double distance = ray.norm();
  if (point.max_distance > 0 &&
      (distance < options.min_distance_factor * point.min_distance ||
       distance > options.max_distance_factor * point.max_distance)) {
    return std::nullopt;
  }
  view.view_cos = distance > 0 ? ray.dot(point.normal) / distance : 1.0;
  if (view.view_cos < options.min_view_cos) return std::nullopt;
  view.octave = camera.PredictOctave(point.max_distance, distance);
  return view;
}

}  // namespace slamdb
