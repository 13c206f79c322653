#include "geometry/rigid3.h"

#include <gtest/gtest.h>

namespace slamdb {
namespace {

TEST(Rigid3d, InverseAndCompose) {
  const Rigid3d a(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized())),
                  Eigen::Vector3d(1, -2, 0.5));
  const Rigid3d b(Eigen::Quaterniond(Eigen::AngleAxisd(-1.1, Eigen::Vector3d::UnitY())),
                  Eigen::Vector3d(0, 4, 1));
  const Eigen::Vector3d x(0.2, 0.3, 5);
  EXPECT_LT(((a * b) * x - a * (b * x)).norm(), 1e-12);
  EXPECT_LT((a.Inverse() * (a * x) - x).norm(), 1e-12);
}

TEST(Sim3d, Inverse) {
  Sim3d s;
  s.scale = 2.5;
  s.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()));
  s.translation = Eigen::Vector3d(1, 2, 3);
  const Eigen::Vector3d x(-1, 0.5, 2);
  EXPECT_LT((s.Inverse() * (s * x) - x).norm(), 1e-12);
}

}  // namespace
}  // namespace slamdb

namespace slamdb {
namespace {

TEST(Sim3dTest, CompositionAppliesRightThenLeftAndInverts) {
  Sim3d a;
  a.scale = 2.0;
  a.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  a.translation = Eigen::Vector3d(1, 2, 3);
  Sim3d b;
  b.scale = 0.5;
  b.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(-0.7, Eigen::Vector3d::UnitX()));
  b.translation = Eigen::Vector3d(-1, 0, 0.5);
  const Eigen::Vector3d x(0.2, -0.4, 1.5);
  EXPECT_LT(((a * b) * x - a * (b * x)).norm(), 1e-12);
  EXPECT_LT(((a * a.Inverse()) * x - x).norm(), 1e-12);
  const Rigid3d r(Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY())),
                  Eigen::Vector3d(3, 1, -2));
  EXPECT_LT((Sim3d::FromRigid(r) * x - r * x).norm(), 1e-12);
}

}  // namespace
}  // namespace slamdb
