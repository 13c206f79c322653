#include "geometry/camera.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/LU>

namespace slamdb {

Camera GuessedCamera(int width, int height) {
  Camera c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = 0.6 * std::max(width, height);
  // Pixel centres are at integers (slamdb's convention), so the centre of
  // the image is at (w - 1) / 2: COLMAP's w / 2 with its corner origin.
  c.cx = 0.5 * (width - 1);
  c.cy = 0.5 * (height - 1);
  return c;
}

std::string Camera::ModelName() const {
  if (IsFisheye()) return "OPENCV_FISHEYE";
  if (!HasDistortion()) return "PINHOLE";
  return k3 == 0 ? "OPENCV" : "FULL_OPENCV";
}

std::string Camera::Validate() const {
  std::ostringstream s;
  auto finite = [](double v) { return std::isfinite(v); };
  if (width <= 0 || height <= 0) {
    s << "image size must be positive (got " << width << "x" << height << ")";
  } else if (!finite(fx) || fx <= 0) {
    s << "fx must be positive (got " << fx << ")";
  } else if (!finite(fy) || fy <= 0) {
    s << "fy must be positive (got " << fy << ")";
  } else if (!finite(cx) || !finite(cy)) {
    s << "cx, cy must be finite";
  } else if (!finite(k1) || !finite(k2) || !finite(p1) || !finite(p2) ||
             !finite(k3) || !finite(k4)) {
    s << "distortion coefficients must be finite";
  } else if (IsFisheye() && (p1 != 0 || p2 != 0)) {
    s << "a Kannala-Brandt camera has no p1, p2";
  } else if (!IsFisheye() && k4 != 0) {
    s << "k4 is a Kannala-Brandt coefficient (the camera is radial-tangential)";
  }
  return s.str();
}

Eigen::Vector2d Camera::Distort(const Eigen::Vector2d& n) const {
  Eigen::Vector2d d;
  if (IsFisheye()) {
    DistortKannalaBrandt(k1, k2, k3, k4, n.x(), n.y(), &d.x(), &d.y());
  } else {
    DistortNormalized(k1, k2, p1, p2, k3, n.x(), n.y(), &d.x(), &d.y());
  }
  return d;
}

namespace {

// The normalized point whose Kannala-Brandt image is `d`: theta from
// theta_d(theta) = |d| by Newton (theta_d is monotonic over the lens's
// field of view), then radius tan(theta). Rays at 90 degrees or more have
// no normalized point; they come out at the radius of 89.9 degrees.
Eigen::Vector2d UndistortKannalaBrandt(const Camera& c, const Eigen::Vector2d& d) {
  const double rd = d.norm();
  if (rd < 1e-12) return d;
  constexpr double kMaxTheta = 89.9 * M_PI / 180;
  double theta = std::min(rd, kMaxTheta);
  for (int it = 0; it < 30; ++it) {
    const double t2 = theta * theta;
    const double f =
        theta * (1 + t2 * (c.k1 + t2 * (c.k2 + t2 * (c.k3 + t2 * c.k4)))) - rd;
    const double df = 1 + t2 * (3 * c.k1 + t2 * (5 * c.k2 + t2 * (7 * c.k3 + t2 * 9 * c.k4)));
    if (!(std::abs(df) > 1e-12)) break;
    const double step = f / df;
    theta = std::clamp(theta - step, 0.0, kMaxTheta);
    if (std::abs(step) < 1e-14) break;
  }
  return d * (std::tan(theta) / rd);
}

}  // namespace

Eigen::Vector2d Camera::Undistort(const Eigen::Vector2d& d) const {
  if (!HasDistortion()) return d;
  if (IsFisheye()) return UndistortKannalaBrandt(*this, d);
  // Newton iterations on f(u) = Distort(u) - d with a numeric Jacobian.
  Eigen::Vector2d u = d;
  for (int it = 0; it < 50; ++it) {
    const Eigen::Vector2d f = Distort(u) - d;
    if (f.squaredNorm() < 1e-24) break;
    const double h = 1e-7;
    Eigen::Matrix2d J;
    J.col(0) = (Distort(u + Eigen::Vector2d(h, 0)) - Distort(u - Eigen::Vector2d(h, 0))) / (2 * h);
    J.col(1) = (Distort(u + Eigen::Vector2d(0, h)) - Distort(u - Eigen::Vector2d(0, h))) / (2 * h);
    const double det = J.determinant();
    if (!std::isfinite(det) || std::abs(det) < 1e-12) break;
    u -= J.inverse() * f;
  }
  return u;
}

Eigen::Vector2d Camera::ImageToNormalized(const Eigen::Vector2d& px) const {
  return Undistort(UndistortedToNormalized(px));
}

Eigen::Vector2d Camera::NormalizedToImage(const Eigen::Vector2d& n) const {
  return NormalizedToUndistorted(Distort(n));
}

Eigen::Vector2d Camera::ImageToUndistorted(const Eigen::Vector2d& px) const {
  return NormalizedToUndistorted(ImageToNormalized(px));
}

Eigen::Matrix3d Camera::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

}  // namespace slamdb
