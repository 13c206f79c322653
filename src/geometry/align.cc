#include "geometry/align.h"

#include <Eigen/SVD>
#include <cmath>

#include "util/check.h"

namespace slamdb {
namespace {

// Relative tolerances of the degeneracy tests. A point set whose RMS spread
// around its centroid is below kMinRelativeSpread times the centroid's norm
// counts as all-equal (the differences are rounding noise); a cross-covariance
// whose second singular value is below kMinSingularRatio times the first one
// has rank < 2 (collinear points), which leaves a rotation about that line
// free.
constexpr double kMinRelativeSpread = 1e-12;
constexpr double kMinSingularRatio = 1e-10;

struct Centered {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double variance = 0;  // Mean squared distance to the centroid.
};

Centered Center(const std::vector<Eigen::Vector3d>& points) {
  Centered c;
  for (const Eigen::Vector3d& p : points) c.mean += p;
  c.mean /= static_cast<double>(points.size());
  for (const Eigen::Vector3d& p : points)
    c.variance += (p - c.mean).squaredNorm();
  c.variance /= static_cast<double>(points.size());
  return c;
}

bool IsSpread(const Centered& c) {
  return std::sqrt(c.variance) > kMinRelativeSpread * c.mean.norm() &&
         c.variance > 0;
}

}  // namespace

std::optional<Sim3d> AlignPointSets(const std::vector<Eigen::Vector3d>& src,
                                    const std::vector<Eigen::Vector3d>& dst,
                                    AlignmentType type) {
  THROW_CHECK_EQ(src.size(), dst.size());
  if (src.size() < 3) return std::nullopt;
  const Centered cs = Center(src);
  const Centered cd = Center(dst);
  if (!IsSpread(cs) || !IsSpread(cd)) return std::nullopt;

  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();  // dst-src cross-covariance.
  for (size_t i = 0; i < src.size(); ++i) {
    cov += (dst[i] - cd.mean) * (src[i] - cs.mean).transpose();
  }
  cov /= static_cast<double>(src.size());

  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(
      cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d& d = svd.singularValues();  // Descending.
  if (!(d(0) > 0) || d(1) <= kMinSingularRatio * d(0)) return std::nullopt;

  // Reflection guard: flip the weakest axis when U V^T is not a rotation.
  Eigen::Vector3d signs = Eigen::Vector3d::Ones();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) {
    signs(2) = -1;
  }
  const Eigen::Matrix3d rotation =
      svd.matrixU() * signs.asDiagonal() * svd.matrixV().transpose();

  Sim3d dst_from_src;
  dst_from_src.rotation = Eigen::Quaterniond(rotation).normalized();
  dst_from_src.scale =
      type == AlignmentType::kSim3 ? d.dot(signs) / cs.variance : 1.0;
  dst_from_src.translation =
      cd.mean - dst_from_src.scale * (dst_from_src.rotation * cs.mean);
  return dst_from_src;
}

}  // namespace slamdb
