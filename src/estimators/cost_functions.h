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

#include <cmath>

#include <ceres/autodiff_cost_function.h>
#include <ceres/sized_cost_function.h>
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

// Reprojection error of a free world point under a free pose, with analytic
// Jacobians (local bundle adjustment evaluates millions of these; autodiff
// with 10-wide jets cost several times more). Parameter blocks: the pose
// cam_from_world as one block of 7, rotation (w x y z; normalized before
// use, so the ambient Jacobian is that of R(q / |q|) X) then translation
// (x y z), for ceres::ProductManifold<QuaternionManifold,
// EuclideanManifold<3>>; and the world point (3). Residuals: 2.
class ReprojectionErrorCost : public ceres::SizedCostFunction<2, 7, 3> {
 public:
  ReprojectionErrorCost(const Eigen::Vector2d& observed_uv,
                        const PinholeIntrinsics& intrinsics,
                        double sqrt_information)
      : observed_uv_(observed_uv),
        intrinsics_(intrinsics),
        sqrt_information_(sqrt_information) {}

  // The caller (a ceres::Problem) takes ownership.
  static ceres::CostFunction* Create(const Eigen::Vector2d& observed_uv,
                                     const PinholeIntrinsics& intrinsics,
                                     double sqrt_information) {
    return new ReprojectionErrorCost(observed_uv, intrinsics,
                                     sqrt_information);
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double* q = parameters[0];
    const double* t = parameters[0] + 4;
    const double* x = parameters[1];
    const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] +
                                  q[3] * q[3]);
    if (!(norm > 0)) return false;
    const double w = q[0] / norm, a = q[1] / norm, b = q[2] / norm,
                 c = q[3] / norm;
    // Rotation matrix of the unit quaternion (w, a, b, c).
    double R[9] = {1 - 2 * (b * b + c * c), 2 * (a * b - w * c),
                   2 * (a * c + w * b),     2 * (a * b + w * c),
                   1 - 2 * (a * a + c * c), 2 * (b * c - w * a),
                   2 * (a * c - w * b),     2 * (b * c + w * a),
                   1 - 2 * (a * a + b * b)};
    double p[3];
    for (int i = 0; i < 3; ++i) {
      p[i] = R[3 * i] * x[0] + R[3 * i + 1] * x[1] + R[3 * i + 2] * x[2] + t[i];
    }
    if (!WeightedPixelResidual(p, intrinsics_, observed_uv_, sqrt_information_,
                               residuals)) {
      return false;
    }
    if (jacobians == nullptr) return true;
    // d residual / d p_cam (2 x 3).
    const double inv_z = 1.0 / p[2];
    const double s = sqrt_information_;
    const double A[6] = {s * intrinsics_.fx * inv_z, 0,
                         -s * intrinsics_.fx * p[0] * inv_z * inv_z, 0,
                         s * intrinsics_.fy * inv_z,
                         -s * intrinsics_.fy * p[1] * inv_z * inv_z};
    if (jacobians[0] != nullptr) {
      // g(w, v) = X + 2 w (v x X) + 2 v x (v x X) for the unit quaternion:
      // dg/dw = 2 (v x X),
      // dg/dv = -2 w [X]_x + 2 ((v.X) I + v X^T - 2 X v^T);
      // then the normalization's Jacobian (I - qn qn^T) / |q|.
      const double v[3] = {a, b, c};
      const double vx = v[0] * x[0] + v[1] * x[1] + v[2] * x[2];
      double G[12];  // 3 x 4, columns (w, a, b, c).
      G[0] = 2 * (v[1] * x[2] - v[2] * x[1]);
      G[4] = 2 * (v[2] * x[0] - v[0] * x[2]);
      G[8] = 2 * (v[0] * x[1] - v[1] * x[0]);
      const double X_cross[9] = {0, -x[2], x[1], x[2], 0, -x[0], -x[1], x[0], 0};
      for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) {
          G[4 * r + 1 + k] = -2 * w * X_cross[3 * r + k] +
                             2 * ((r == k ? vx : 0) + v[r] * x[k] -
                                  2 * x[r] * v[k]);
        }
      }
      const double qn[4] = {w, a, b, c};
      double GP[12];  // G (I - qn qn^T) / |q|.
      for (int r = 0; r < 3; ++r) {
        double gq = 0;
        for (int k = 0; k < 4; ++k) gq += G[4 * r + k] * qn[k];
        for (int k = 0; k < 4; ++k) {
          GP[4 * r + k] = (G[4 * r + k] - gq * qn[k]) / norm;
        }
      }
      for (int r = 0; r < 2; ++r) {
        for (int k = 0; k < 4; ++k) {
          jacobians[0][7 * r + k] = A[3 * r] * GP[k] + A[3 * r + 1] * GP[4 + k] +
                                    A[3 * r + 2] * GP[8 + k];
        }
        // d residual / d translation = d residual / d p_cam.
        for (int k = 0; k < 3; ++k) jacobians[0][7 * r + 4 + k] = A[3 * r + k];
      }
    }
    if (jacobians[1] != nullptr) {
      for (int r = 0; r < 2; ++r) {
        for (int k = 0; k < 3; ++k) {
          jacobians[1][3 * r + k] = A[3 * r] * R[k] + A[3 * r + 1] * R[3 + k] +
                                    A[3 * r + 2] * R[6 + k];
        }
      }
    }
    return true;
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
