// Camera models: pinhole intrinsics with OpenCV radial-tangential distortion
// (k1, k2, p1, p2, k3; all zero is the plain pinhole), or the Kannala-Brandt
// equidistant fisheye model (OpenCV's cv::fisheye, COLMAP's OPENCV_FISHEYE,
// ORB-SLAM3's KannalaBrandt8): a ray at angle theta from the axis lands at
// radius theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 +
// k4 theta^8) in normalized coordinates.
//
// Coordinates: "image" pixels are what the sensor saw (distorted);
// "undistorted" pixels are the same rays projected by the ideal pinhole
// K = [fx 0 cx; 0 fy cy; 0 0 1]; "normalized" is K^-1 applied to those.
#pragma once

#include <string>

#include <Eigen/Core>

namespace slamdb {

// OpenCV's radial-tangential distortion of the normalized point (x, y):
// Camera::Distort, templated so that Ceres cost functions (jets) share it;
// the coefficients are of type K, double or T (a refinement of them).
template <typename T, typename K>
void DistortNormalized(const K& k1, const K& k2, const K& p1, const K& p2, const K& k3,
                       const T& x, const T& y, T* xd, T* yd) {
  const T r2 = x * x + y * y;
  const T radial = T(1) + r2 * (T(k1) + r2 * (T(k2) + r2 * T(k3)));
  *xd = x * radial + T(2.0 * p1) * x * y + T(p2) * (r2 + T(2) * x * x);
  *yd = y * radial + T(p1) * (r2 + T(2) * y * y) + T(2.0 * p2) * x * y;
}

// The Kannala-Brandt distortion of the normalized point (x, y) (a ray
// (x, y, 1)), templated for Ceres jets as DistortNormalized.
template <typename T, typename K>
void DistortKannalaBrandt(const K& k1, const K& k2, const K& k3, const K& k4, const T& x,
                          const T& y, T* xd, T* yd) {
  using std::atan;
  using std::sqrt;
  const T r2 = x * x + y * y;
  if (r2 < T(1e-16)) {  // theta_d / r -> 1 at the axis.
    *xd = x;
    *yd = y;
    return;
  }
  const T r = sqrt(r2);
  const T theta = atan(r);
  const T t2 = theta * theta;
  const T theta_d = theta * (T(1) + t2 * (T(k1) + t2 * (T(k2) + t2 * (T(k3) + t2 * T(k4)))));
  *xd = x * theta_d / r;
  *yd = y * theta_d / r;
}

enum class CameraModel {
  kRadialTangential,  // Pinhole + OpenCV k1 k2 p1 p2 k3.
  kKannalaBrandt,     // Equidistant fisheye k1 k2 k3 k4 (p1 = p2 = 0).
};

struct Camera {
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  double k4 = 0;  // Kannala-Brandt only.
  // Last, so that Camera{w, h, fx, fy, cx, cy} still reads as before.
  CameraModel model = CameraModel::kRadialTangential;

  bool IsFisheye() const { return model == CameraModel::kKannalaBrandt; }
  // Whether image pixels differ from the pinhole K's (always for a fisheye).
  bool HasDistortion() const {
    return IsFisheye() || k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0 || k3 != 0;
  }
  // COLMAP's name: "PINHOLE" without distortion, "OPENCV" (k3 = 0) or
  // "FULL_OPENCV", "OPENCV_FISHEYE" for Kannala-Brandt.
  std::string ModelName() const;

  // Empty when valid, else what is wrong ("fx must be positive", ...).
  std::string Validate() const;

  // Normalized point -> distorted normalized point.
  Eigen::Vector2d Distort(const Eigen::Vector2d& normalized) const;
  // Inverse of Distort by fixed-point/Newton iteration.
  Eigen::Vector2d Undistort(const Eigen::Vector2d& distorted_normalized) const;

  Eigen::Vector2d ImageToNormalized(const Eigen::Vector2d& image_px) const;
  Eigen::Vector2d NormalizedToImage(const Eigen::Vector2d& normalized) const;
  Eigen::Vector2d ImageToUndistorted(const Eigen::Vector2d& image_px) const;
  Eigen::Vector2d UndistortedToNormalized(const Eigen::Vector2d& px) const {
    return {(px.x() - cx) / fx, (px.y() - cy) / fy};
  }
  Eigen::Vector2d NormalizedToUndistorted(const Eigen::Vector2d& n) const {
    return {fx * n.x() + cx, fy * n.y() + cy};
  }
  Eigen::Matrix3d K() const;
};

// The camera to start from when none is given: a pinhole with focal length
// 0.6 x the larger image side (a 80-degree field of view across it) and the
// principal point at the image centre, no distortion. COLMAP guesses 1.2 x
// (45 degrees) for an image without EXIF; from there slamdb's
// self-calibration went the wrong way on vamr_desk (true fx 421: 902 -> 991)
// and a third of the way on kitti00_200 (true 719: 1489 -> 1244, ATE 10 m),
// while from 0.6 x it reached 431 and 706 in one pass (see issue 19's note).
Camera GuessedCamera(int width, int height);

}  // namespace slamdb
