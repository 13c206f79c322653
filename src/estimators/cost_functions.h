// Ceres cost functions for monocular reprojection errors.
//
// Conventions shared by every functor here:
// - A pose is cam_from_world, split into two parameter blocks: the rotation
//   as a unit quaternion in Ceres order (w, x, y, z; use it with
//   ceres::QuaternionManifold) and the translation (x, y, z).
// - Observations are undistorted pixels (u, v) under the pinhole
//   K = [fx 0 cx; 0 fy cy; 0 0 1].
// - The residual is sqrt_information * (projection - observation), so its
//   squared norm is the information-weighted chi2 (ORB-SLAM: an observation at
//   pyramid level `octave` has sqrt_information = 1 / scale_factor^octave).
// - A point at depth <= kMinDepth in the camera makes the evaluation fail
//   (returns false), so Ceres rejects steps that move points behind the
//   camera. Callers must not add residuals whose point starts behind it.
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/Core>

namespace slamdb {

// Pinhole intrinsics of undistorted pixels, as passed to the functors.
struct PinholeIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;

  // Reads fx, fy, cx, cy from K = [fx 0 cx; 0 fy cy; 0 0 1].
  static PinholeIntrinsics FromK(const Eigen::Matrix3d& K) {
    return {K(0, 0), K(1, 1), K(0, 2), K(1, 2)};
  }
};

// Smallest camera-frame depth for which a projection is evaluated.
constexpr double kMinDepth = 1e-9;

// Projects the camera-frame point `p_cam` to pixels and writes the weighted
// residual. Returns false for points at depth <= kMinDepth.
template <typename T>
inline bool WeightedPixelResidual(const T* p_cam,
                                  const PinholeIntrinsics& intrinsics,
                                  const Eigen::Vector2d& observed_uv,
                                  double sqrt_information, T* residuals) {
  if (p_cam[2] <= T(kMinDepth)) return false;
  const T inv_z = T(1) / p_cam[2];
  const T u = T(intrinsics.fx) * p_cam[0] * inv_z + T(intrinsics.cx);
  const T v = T(intrinsics.fy) * p_cam[1] * inv_z + T(intrinsics.cy);
  residuals[0] = T(sqrt_information) * (u - T(observed_uv.x()));
  residuals[1] = T(sqrt_information) * (v - T(observed_uv.y()));
  return true;
}

// Reprojection error of a free world point under a free pose. Parameter
// blocks: cam_from_world rotation (4, w x y z), cam_from_world translation
// (3), world point (3). Residuals: 2.
class ReprojectionErrorCostFunctor {
 public:
  ReprojectionErrorCostFunctor(const Eigen::Vector2d& observed_uv,
                               const PinholeIntrinsics& intrinsics,
                               double sqrt_information)
      : observed_uv_(observed_uv),
        intrinsics_(intrinsics),
        sqrt_information_(sqrt_information) {}

  // The caller (a ceres::Problem) takes ownership.
  static ceres::CostFunction* Create(const Eigen::Vector2d& observed_uv,
                                     const PinholeIntrinsics& intrinsics,
                                     double sqrt_information) {
    return new ceres::AutoDiffCostFunction<ReprojectionErrorCostFunctor, 2, 4,
                                           3, 3>(
        new ReprojectionErrorCostFunctor(observed_uv, intrinsics,
                                         sqrt_information));
  }

  template <typename T>
  bool operator()(const T* cam_from_world_rotation,
                  const T* cam_from_world_translation, const T* point3d,
                  T* residuals) const {
    T p_cam[3];
    ceres::QuaternionRotatePoint(cam_from_world_rotation, point3d, p_cam);
    p_cam[0] += cam_from_world_translation[0];
    p_cam[1] += cam_from_world_translation[1];
    p_cam[2] += cam_from_world_translation[2];
    return WeightedPixelResidual(p_cam, intrinsics_, observed_uv_,
                                 sqrt_information_, residuals);
  }

 private:
  const Eigen::Vector2d observed_uv_;
  const PinholeIntrinsics intrinsics_;
  const double sqrt_information_;
};

// Reprojection error of a constant world point under a free pose (motion-only
// BA, PnP refinement). Parameter blocks: cam_from_world rotation (4, w x y z),
// cam_from_world translation (3). Residuals: 2.
class PoseOnlyReprojectionErrorCostFunctor {
 public:
  PoseOnlyReprojectionErrorCostFunctor(const Eigen::Vector2d& observed_uv,
                                       const Eigen::Vector3d& point3d,
                                       const PinholeIntrinsics& intrinsics,
                                       double sqrt_information)
      : observed_uv_(observed_uv),
        point3d_(point3d),
        intrinsics_(intrinsics),
        sqrt_information_(sqrt_information) {}

  // The caller (a ceres::Problem) takes ownership.
  static ceres::CostFunction* Create(const Eigen::Vector2d& observed_uv,
                                     const Eigen::Vector3d& point3d,
                                     const PinholeIntrinsics& intrinsics,
                                     double sqrt_information) {
    return new ceres::AutoDiffCostFunction<PoseOnlyReprojectionErrorCostFunctor,
                                           2, 4, 3>(
        new PoseOnlyReprojectionErrorCostFunctor(observed_uv, point3d,
                                                 intrinsics, sqrt_information));
  }

  template <typename T>
  bool operator()(const T* cam_from_world_rotation,
                  const T* cam_from_world_translation, T* residuals) const {
    const T point3d[3] = {T(point3d_.x()), T(point3d_.y()), T(point3d_.z())};
    T p_cam[3];
    ceres::QuaternionRotatePoint(cam_from_world_rotation, point3d, p_cam);
    p_cam[0] += cam_from_world_translation[0];
    p_cam[1] += cam_from_world_translation[1];
    p_cam[2] += cam_from_world_translation[2];
    return WeightedPixelResidual(p_cam, intrinsics_, observed_uv_,
                                 sqrt_information_, residuals);
  }

 private:
  const Eigen::Vector2d observed_uv_;
  const Eigen::Vector3d point3d_;
  const PinholeIntrinsics intrinsics_;
  const double sqrt_information_;
};

}  // namespace slamdb
