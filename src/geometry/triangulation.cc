#include "geometry/triangulation.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/SVD>

#include "util/check.h"

namespace slamdb {
namespace {

// Appends the two DLT rows of one observation to `A` at `row`.
template <typename Matrix>
void AddDltRows(const Rigid3d& cam_from_world, const Eigen::Vector2d& point,
                int row, Matrix* A) {
  const Eigen::Matrix<double, 3, 4> P = cam_from_world.ToMatrix();
  A->row(row) = point.x() * P.row(2) - P.row(0);
  A->row(row + 1) = point.y() * P.row(2) - P.row(1);
}

// Dehomogenizes the DLT null vector; nullopt at infinity or when not finite.
std::optional<Eigen::Vector3d> Dehomogenize(const Eigen::Vector4d& X) {
  const double w = X(3);
  if (!X.allFinite() ||
      std::abs(w) <= 1e3 * std::numeric_limits<double>::epsilon() * X.norm()) {
    return std::nullopt;
  }
  const Eigen::Vector3d point = X.head<3>() / w;
  if (!point.allFinite()) return std::nullopt;
  return point;
}

}  // namespace

std::optional<Eigen::Vector3d> TriangulatePoint(
    const Rigid3d& cam1_from_world, const Rigid3d& cam2_from_world,
    const Eigen::Vector2d& point1, const Eigen::Vector2d& point2) {
  Eigen::Matrix4d A;
  AddDltRows(cam1_from_world, point1, 0, &A);
  AddDltRows(cam2_from_world, point2, 2, &A);
  const Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  return Dehomogenize(svd.matrixV().col(3));
}

std::optional<Eigen::Vector3d> TriangulateMultiViewPoint(
    const std::vector<Rigid3d>& cams_from_world,
    const std::vector<Eigen::Vector2d>& points) {
  THROW_CHECK_EQ(cams_from_world.size(), points.size());
  if (points.size() < 2) return std::nullopt;
  Eigen::Matrix<double, Eigen::Dynamic, 4> A(2 * points.size(), 4);
  for (size_t i = 0; i < points.size(); ++i) {
    AddDltRows(cams_from_world[i], points[i], static_cast<int>(2 * i), &A);
  }
  const Eigen::JacobiSVD<Eigen::Matrix<double, Eigen::Dynamic, 4>> svd(
      A, Eigen::ComputeFullV);
  return Dehomogenize(svd.matrixV().col(3));
}

double ParallaxAngleDeg(const Eigen::Vector3d& center1,
                        const Eigen::Vector3d& center2,
                        const Eigen::Vector3d& point3d) {
  const Eigen::Vector3d ray1 = point3d - center1;
  const Eigen::Vector3d ray2 = point3d - center2;
  const double norms = ray1.norm() * ray2.norm();
  if (norms == 0.0) return 0.0;
  // atan2 of |cross| and dot is accurate for small angles, unlike acos.
  const double angle = std::atan2(ray1.cross(ray2).norm(), ray1.dot(ray2));
  return angle * 180.0 / M_PI;
}

double ParallaxAngleDeg(const Rigid3d& cam1_from_world,
                        const Rigid3d& cam2_from_world,
                        const Eigen::Vector3d& point3d) {
  return ParallaxAngleDeg(cam1_from_world.Inverse().translation,
                          cam2_from_world.Inverse().translation, point3d);
}

double SquaredReprojectionErrorPx(const Rigid3d& cam_from_world,
                                  const Eigen::Vector3d& point3d,
                                  const Eigen::Vector2d& point,
                                  const Eigen::Vector2d& focal_length) {
  const Eigen::Vector3d x = cam_from_world * point3d;
  if (x.z() == 0.0) return std::numeric_limits<double>::infinity();
  const Eigen::Vector2d residual =
      (x.head<2>() / x.z() - point).cwiseProduct(focal_length);
  return residual.squaredNorm();
}

bool TriangulationOptions::Check() const {
  return max_reproj_error_px > 0.0 && min_parallax_deg >= 0.0 &&
         min_parallax_deg < 180.0;
}

std::optional<Eigen::Vector3d> TriangulatePointChecked(
    const Rigid3d& cam1_from_world, const Rigid3d& cam2_from_world,
    const Eigen::Vector2d& point1, const Eigen::Vector2d& point2,
    const Eigen::Vector2d& focal_length1, const Eigen::Vector2d& focal_length2,
    const TriangulationOptions& options) {
  THROW_CHECK(options.Check());
  const std::optional<Eigen::Vector3d> point3d =
      TriangulatePoint(cam1_from_world, cam2_from_world, point1, point2);
  if (!point3d) return std::nullopt;
  if (DepthInCamera(cam1_from_world, *point3d) <= 0.0 ||
      DepthInCamera(cam2_from_world, *point3d) <= 0.0) {
    return std::nullopt;
  }
  const double max_sq_error =
      options.max_reproj_error_px * options.max_reproj_error_px;
  if (SquaredReprojectionErrorPx(cam1_from_world, *point3d, point1,
                                 focal_length1) > max_sq_error ||
      SquaredReprojectionErrorPx(cam2_from_world, *point3d, point2,
                                 focal_length2) > max_sq_error) {
    return std::nullopt;
  }
  if (ParallaxAngleDeg(cam1_from_world, cam2_from_world, *point3d) <
      options.min_parallax_deg) {
    return std::nullopt;
  }
  return point3d;
}

}  // namespace slamdb
