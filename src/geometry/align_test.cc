#include "geometry/align.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "util/check.h"

namespace slamdb {
namespace {

Sim3d RandomSim3(std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Sim3d s;
  s.scale = std::exp(2.0 * u(*rng));  // 0.14 .. 7.4
  s.rotation =
      Eigen::Quaterniond(u(*rng), u(*rng), u(*rng), u(*rng)).normalized();
  s.translation = 10.0 * Eigen::Vector3d(u(*rng), u(*rng), u(*rng));
  return s;
}

std::vector<Eigen::Vector3d> RandomPoints(int n, std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < n; ++i) points.emplace_back(u(*rng), u(*rng), u(*rng));
  return points;
}

std::vector<Eigen::Vector3d> Transform(const Sim3d& s,
                                       const std::vector<Eigen::Vector3d>& x) {
  std::vector<Eigen::Vector3d> y;
  for (const Eigen::Vector3d& p : x) y.push_back(s * p);
  return y;
}

TEST(AlignPointSets, RecoversExactSim3) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const Sim3d truth = RandomSim3(&rng);
    const std::vector<Eigen::Vector3d> src = RandomPoints(3 + trial * 5, &rng);
    const std::optional<Sim3d> est = AlignPointSets(src, Transform(truth, src));
    ASSERT_TRUE(est.has_value());
    EXPECT_NEAR(est->scale, truth.scale, 1e-9 * truth.scale);
    EXPECT_LT(est->rotation.angularDistance(truth.rotation), 1e-9);
    EXPECT_LT((est->translation - truth.translation).norm(), 1e-9);
  }
}

TEST(AlignPointSets, NoisyPointsRecoveredWithinTheNoise) {
  std::mt19937 rng(11);
  const double sigma = 0.01;
  std::normal_distribution<double> noise(0.0, sigma);
  const Sim3d truth = RandomSim3(&rng);
  const std::vector<Eigen::Vector3d> src = RandomPoints(500, &rng);
  std::vector<Eigen::Vector3d> dst = Transform(truth, src);
  for (Eigen::Vector3d& p : dst)
    p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  const std::optional<Sim3d> est = AlignPointSets(src, dst);
  ASSERT_TRUE(est.has_value());
  // The fitted transform moves every source point less than one noise sigma
  // away from where the true transform puts it (parameter errors shrink with
  // 1/sqrt(n); this bound holds with a wide margin).
  for (const Eigen::Vector3d& p : src) {
    EXPECT_LT((*est * p - truth * p).norm(), sigma);
  }
  // Points span ~5 units, dst ~5 * scale: the relative scale error is of the
  // order sigma / (5 * scale * sqrt(n)).
  EXPECT_NEAR(est->scale, truth.scale, sigma / 5.0);
  EXPECT_LT(est->rotation.angularDistance(truth.rotation), sigma / truth.scale);
}

TEST(AlignPointSets, Se3KeepsScaleOne) {
  std::mt19937 rng(3);
  Sim3d truth = RandomSim3(&rng);
  truth.scale = 1.0;
  const std::vector<Eigen::Vector3d> src = RandomPoints(30, &rng);
  const std::optional<Sim3d> est =
      AlignPointSets(src, Transform(truth, src), AlignmentType::kSE3);
  ASSERT_TRUE(est.has_value());
  EXPECT_EQ(est->scale, 1.0);
  EXPECT_LT(est->rotation.angularDistance(truth.rotation), 1e-9);
  EXPECT_LT((est->translation - truth.translation).norm(), 1e-9);

  // With a true scale of 3, SE(3) still reports 1 and fits the best rigid
  // motion: the centroids coincide, the rotation is still exact.
  truth.scale = 3.0;
  const std::vector<Eigen::Vector3d> dst = Transform(truth, src);
  const std::optional<Sim3d> rigid =
      AlignPointSets(src, dst, AlignmentType::kSE3);
  ASSERT_TRUE(rigid.has_value());
  EXPECT_EQ(rigid->scale, 1.0);
  EXPECT_LT(rigid->rotation.angularDistance(truth.rotation), 1e-9);
  Eigen::Vector3d mean_src = Eigen::Vector3d::Zero(),
                  mean_dst = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < src.size(); ++i) {
    mean_src += *rigid * src[i];
    mean_dst += dst[i];
  }
  EXPECT_LT((mean_src - mean_dst).norm() / src.size(), 1e-9);
}

TEST(AlignPointSets, DegenerateInputGivesNullopt) {
  std::mt19937 rng(5);
  const Sim3d truth = RandomSim3(&rng);
  // Fewer than three points.
  std::vector<Eigen::Vector3d> two = {{0, 0, 0}, {1, 2, 3}};
  EXPECT_FALSE(AlignPointSets(two, Transform(truth, two)).has_value());
  EXPECT_FALSE(AlignPointSets({}, {}).has_value());
  // All equal.
  std::vector<Eigen::Vector3d> same(10, Eigen::Vector3d(1, 2, 3));
  EXPECT_FALSE(AlignPointSets(same, Transform(truth, same)).has_value());
  // Collinear (rotation about the line undetermined), in either set.
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 10; ++i)
    line.push_back(Eigen::Vector3d(1, 2, 3) + i * Eigen::Vector3d(0.3, -1, 2));
  EXPECT_FALSE(AlignPointSets(line, Transform(truth, line)).has_value());
  EXPECT_FALSE(AlignPointSets(line, Transform(truth, line), AlignmentType::kSE3)
                   .has_value());
  const std::vector<Eigen::Vector3d> cloud = RandomPoints(10, &rng);
  EXPECT_FALSE(AlignPointSets(cloud, line).has_value());
  EXPECT_FALSE(AlignPointSets(cloud, same).has_value());
  // Three points not on a line are enough.
  std::vector<Eigen::Vector3d> triangle = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_TRUE(AlignPointSets(triangle, Transform(truth, triangle)).has_value());
}

TEST(AlignPointSets, MismatchedSizesAreABug) {
  std::vector<Eigen::Vector3d> a(4, Eigen::Vector3d::Zero()),
      b(3, Eigen::Vector3d::Zero());
  EXPECT_THROW(AlignPointSets(a, b), CheckError);
}

}  // namespace
}  // namespace slamdb
