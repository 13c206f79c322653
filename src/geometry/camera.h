// Camera model: pinhole intrinsics with OpenCV radial-tangential distortion
// (k1, k2, p1, p2, k3). All zero distortion is the plain pinhole model.
//
// Coordinates: "image" pixels are what the sensor saw (distorted);
// "undistorted" pixels are the same rays projected by the ideal pinhole
// K = [fx 0 cx; 0 fy cy; 0 0 1]; "normalized" is K^-1 applied to those.
#pragma once

#include <string>

#include <Eigen/Core>

namespace slamdb {

struct Camera {
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;

  bool HasDistortion() const {
    return k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0 || k3 != 0;
  }
  // "PINHOLE" without distortion, else "OPENCV" (COLMAP's names; k3 must be 0
  // for COLMAP's OPENCV model, "FULL_OPENCV" otherwise).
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

}  // namespace slamdb
