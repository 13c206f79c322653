// Triangulation of 3-D points from calibrated views.
//
// Conventions: every pose is `cam_from_world` (x_cam = R * x_world + t); an
// observation is a normalized image point (K^-1 applied to an undistorted
// pixel, see camera.h), i.e. the ray direction (x, y, 1) in camera
// coordinates. All functions are pure and thread-safe.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "geometry/rigid3.h"

namespace slamdb {

// Linear (DLT) triangulation of one point observed in two views: the world
// point whose homogeneous coordinates minimize the algebraic error of
// x_i ~ [R_i | t_i] X (Hartley & Zisserman 12.2). Returns nullopt when the
// solution is at infinity or not finite (parallel rays, identical views).
// Positive depth is not checked; see TriangulatePointChecked.
std::optional<Eigen::Vector3d> TriangulatePoint(
    const Rigid3d& cam1_from_world, const Rigid3d& cam2_from_world,
    const Eigen::Vector2d& point1, const Eigen::Vector2d& point2);

// The same DLT over N >= 2 views. Returns nullopt when fewer than two views
// are given or the solution is at infinity or not finite.
// Precondition: cams_from_world.size() == points.size() (CheckError otherwise).
std::optional<Eigen::Vector3d> TriangulateMultiViewPoint(
    const std::vector<Rigid3d>& cams_from_world,
    const std::vector<Eigen::Vector2d>& points);

// Angle in degrees, in [0, 180], between the rays from the two projection
// centers to `point3d` (0 when the point coincides with a center).
double ParallaxAngleDeg(const Eigen::Vector3d& center1,
                        const Eigen::Vector3d& center2,
                        const Eigen::Vector3d& point3d);

// The same for two poses, whose projection centers are
// cam_from_world.Inverse().translation.
double ParallaxAngleDeg(const Rigid3d& cam1_from_world,
                        const Rigid3d& cam2_from_world,
                        const Eigen::Vector3d& point3d);

// Depth (z in the camera frame) of a world point.
inline double DepthInCamera(const Rigid3d& cam_from_world,
                            const Eigen::Vector3d& point3d) {
  return (cam_from_world * point3d).z();
}

// Squared reprojection error in pixels of a world point against a normalized
// observation, for a pinhole with focal lengths (fx, fy): the normalized
// residual scaled by the focal lengths. The point is projected whatever the
// sign of its depth; infinity when the depth is zero.
double SquaredReprojectionErrorPx(const Rigid3d& cam_from_world,
                                  const Eigen::Vector3d& point3d,
                                  const Eigen::Vector2d& point,
                                  const Eigen::Vector2d& focal_length);

struct TriangulationOptions {
  // Largest accepted reprojection error in each view, in pixels.
  double max_reproj_error_px = 2.0;
  // Smallest accepted parallax angle between the two rays, in degrees.
  double min_parallax_deg = 1.0;

  bool Check() const;
};

// Two-view triangulation that keeps only well-conditioned points: returns the
// world point when it has positive depth in both views, a reprojection error
// below options.max_reproj_error_px in both views (focal_length1/2 are the
// (fx, fy) of each view, to measure the error in pixels) and a parallax of at
// least options.min_parallax_deg; nullopt otherwise.
// Precondition: options.Check() (CheckError otherwise).
std::optional<Eigen::Vector3d> TriangulatePointChecked(
    const Rigid3d& cam1_from_world, const Rigid3d& cam2_from_world,
    const Eigen::Vector2d& point1, const Eigen::Vector2d& point2,
    const Eigen::Vector2d& focal_length1, const Eigen::Vector2d& focal_length2,
    const TriangulationOptions& options = TriangulationOptions());

}  // namespace slamdb
