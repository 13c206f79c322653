// Camera and pyramid constants shared by the tracking and recovery stages,
// and ORB-SLAM's visibility test of a map point in a frame
// (Frame::isInFrustum with MapPoint::PredictScale).
//
// Thread safety: TrackingCamera is immutable after construction; the free
// functions are pure.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "geometry/camera.h"
#include "geometry/rigid3.h"
#include "scene/map.h"

namespace slamdb {

// The pinhole K of the undistorted keypoints, the box the undistorted image
// covers, and the pyramid's scale factors.
class TrackingCamera {
 public:
  // `scale_factors[l]` = scale_factor^l (OrbExtractor::ScaleFactors()).
  // Preconditions (CheckError otherwise): camera.Validate() is empty,
  // scale_factors is non-empty and starts with 1.
  TrackingCamera(const Camera& camera, const std::vector<double>& scale_factors);

  const Eigen::Matrix3d& K() const { return K_; }
  const std::vector<double>& ScaleFactors() const { return scale_factors_; }
  int NumLevels() const { return static_cast<int>(scale_factors_.size()); }
  // scale_factors[1] (1.2 by default); 1 for a single-level pyramid.
  double ScaleFactor() const { return scale_factor_; }

  // Whether an undistorted pixel lies in the undistorted image's bounding
  // box (ORB-SLAM's mnMinX..mnMaxX, mnMinY..mnMaxY).
  bool InImage(double u, double v) const {
    return u >= min_u_ && u < max_u_ && v >= min_v_ && v < max_v_;
  }

  // Pixel of a world point; false (pixel unset) unless its depth is > 0.
  bool Project(const Rigid3d& cam_from_world, const Eigen::Vector3d& point3d,
               Eigen::Vector2d* uv, double* depth) const;

  // ORB-SLAM's MapPoint::PredictScale: the pyramid level at which a point
  // whose farthest matchable distance is `max_distance` appears from
  // `distance`, clamped to the pyramid. 0 when max_distance <= 0 (unknown).
  int PredictOctave(double max_distance, double distance) const;

 private:
  Eigen::Matrix3d K_;
  std::vector<double> scale_factors_;
  double scale_factor_ = 1.0;
  double log_scale_factor_ = 0.0;
  double min_u_ = 0, max_u_ = 0, min_v_ = 0, max_v_ = 0;
};

struct VisibilityOptions {
  // A point is in view when the angle between its mean viewing direction
  // and the ray from the camera has a cosine of at least this (ORB-SLAM 0.5).
  double min_view_cos = 0.5;
  // ... and its distance lies in [min_distance_factor * min_distance,
  // max_distance_factor * max_distance] (ORB-SLAM 0.8, 1.2).
  double min_distance_factor = 0.8;
  double max_distance_factor = 1.2;

  bool Check() const;
};

// Where a visible map point is predicted in a frame.
struct PointInView {
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  double depth = 0;
  double view_cos = 1;
  int octave = 0;
};

// ORB-SLAM's Frame::isInFrustum: the point's prediction when it projects
// into the image with positive depth, lies within its scale-invariance
// distance range and is viewed within the cone of its normal; nullopt
// otherwise. The range test is skipped for points with an unknown range
// (max_distance <= 0). `camera_center` is cam_from_world.Inverse().translation.
std::optional<PointInView> ProjectIfVisible(const MapPoint& point,
                                            const Rigid3d& cam_from_world,
                                            const Eigen::Vector3d& camera_center,
                                            const TrackingCamera& camera,
                                            const VisibilityOptions& options);

}  // namespace slamdb
