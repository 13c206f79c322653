// Rigid and similarity transforms. Named for what they map, e.g.
// `cam_from_world` maps world coordinates into the camera frame.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace slamdb {

struct Rigid3d {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Rigid3d() = default;
  Rigid3d(const Eigen::Quaterniond& r, const Eigen::Vector3d& t)
      : rotation(r.normalized()), translation(t) {}

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const {
    return rotation * x + translation;
  }
  // (a * b)(x) = a(b(x)).
  Rigid3d operator*(const Rigid3d& b) const {
    return Rigid3d(rotation * b.rotation, rotation * b.translation + translation);
  }
  Rigid3d Inverse() const {
    const Eigen::Quaterniond r_inv = rotation.conjugate();
    return Rigid3d(r_inv, -(r_inv * translation));
  }
  Eigen::Matrix<double, 3, 4> ToMatrix() const {
    Eigen::Matrix<double, 3, 4> m;
    m.leftCols<3>() = rotation.toRotationMatrix();
    m.col(3) = translation;
    return m;
  }
};

// x -> scale * R x + t.
struct Sim3d {
  double scale = 1.0;
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const {
    return scale * (rotation * x) + translation;
  }
  Sim3d Inverse() const {
    Sim3d inv;
    inv.scale = 1.0 / scale;
    inv.rotation = rotation.conjugate();
    inv.translation = -(inv.scale * (inv.rotation * translation));
    return inv;
  }
  // (a * b)(x) = a(b(x)).
  Sim3d operator*(const Sim3d& b) const {
    Sim3d c;
    c.scale = scale * b.scale;
    c.rotation = (rotation * b.rotation).normalized();
    c.translation = scale * (rotation * b.translation) + translation;
    return c;
  }
  static Sim3d FromRigid(const Rigid3d& r) {
    Sim3d s;
    s.rotation = r.rotation;
    s.translation = r.translation;
    return s;
  }
};

// A camera pose in a world moved by a similarity (x_new = S x_old, a map
// merge): the same camera, its translation in the new world's units.
inline Rigid3d MovePose(const Rigid3d& cam_from_world, const Sim3d& new_from_old) {
  const Sim3d moved = Sim3d::FromRigid(cam_from_world) * new_from_old.Inverse();
  return Rigid3d(moved.rotation, moved.translation / moved.scale);
}

// Angle of the rotation between two orientations, in degrees.
inline double RotationAngleDeg(const Eigen::Quaterniond& a,
                               const Eigen::Quaterniond& b) {
  return a.angularDistance(b) * 180.0 / M_PI;
}

}  // namespace slamdb
