#include "mapping/triangulation_search.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "mapping/mapping_test_util.h"

namespace slamdb {
namespace {

class TriangulationSearchTest : public ::testing::Test {
 protected:
  void SetUp() override {
    world_ = test::MakeWorld();
    context_ = MappingContext::Create(world_.camera, world_.scale_factors);
    kf1_ = test::MakeKeyframe(world_, 0, test::PathPose(0));
    kf2_ = test::MakeKeyframe(world_, 2, test::PathPose(2));
  }

  // World points with a keypoint in both keyframes.
  int NumCommon() const {
    std::set<int> a(kf1_.truth.begin(), kf1_.truth.end());
    int n = 0;
    std::set<int> b(kf2_.truth.begin(), kf2_.truth.end());
    for (int t : a) n += t >= 0 && b.count(t);
    return n;
  }

  test::SyntheticWorld world_;
  MappingContext context_;
  test::SyntheticKeyframe kf1_, kf2_;
};

TEST_F(TriangulationSearchTest, FundamentalMatrixHoldsForTrueMatches) {
  const Eigen::Matrix3d F = FundamentalFromPoses(
      kf1_.keyframe.cam_from_world, kf2_.keyframe.cam_from_world, context_.K);
  for (const Eigen::Vector3d& x : world_.points) {
    const Eigen::Vector3d x1 =
        context_.K * (kf1_.keyframe.cam_from_world * x);
    const Eigen::Vector3d x2 =
        context_.K * (kf2_.keyframe.cam_from_world * x);
    const Eigen::Vector3d l = F * (x1 / x1.z());
    // Pixel distance of x2 to the epipolar line of x1.
    EXPECT_LT(std::abs(l.dot(x2 / x2.z())) / l.head<2>().norm(), 1e-6);
  }
}

TEST_F(TriangulationSearchTest, MatchesAreCorrectAndPlentiful) {
  const std::vector<KeypointPair> pairs =
      SearchForTriangulation(kf1_.keyframe, kf2_.keyframe, context_);
  std::set<int> used1, used2;
  for (const KeypointPair& p : pairs) {
    EXPECT_GE(kf1_.truth[p.idx1], 0) << "distractor or decoy matched";
    EXPECT_EQ(kf1_.truth[p.idx1], kf2_.truth[p.idx2]) << "wrong match";
    EXPECT_LE(p.distance, kThLow);
    EXPECT_TRUE(used1.insert(p.idx1).second);
    EXPECT_TRUE(used2.insert(p.idx2).second);
  }
  for (size_t k = 1; k < pairs.size(); ++k) {
    EXPECT_LT(pairs[k - 1].idx1, pairs[k].idx1);
  }
  EXPECT_GT(pairs.size(), 0.8 * NumCommon());
}

TEST_F(TriangulationSearchTest, KeypointsWithPointsAreSkipped) {
  Keyframe kf1 = kf1_.keyframe;
  kf1.point_ids.assign(kf1.keypoints().size(), kInvalidPoint3dId);
  for (size_t i = 0; i < kf1.point_ids.size(); i += 2) kf1.point_ids[i] = 99;
  Keyframe kf2 = kf2_.keyframe;
  kf2.point_ids.assign(kf2.keypoints().size(), kInvalidPoint3dId);
  for (const KeypointPair& p : SearchForTriangulation(kf1, kf2, context_)) {
    EXPECT_EQ(kf1.point_ids[p.idx1], kInvalidPoint3dId);
  }
}

TEST_F(TriangulationSearchTest, EpipolarConstraintRejectsDecoys) {
  // Without the epipolar band (and the ratio test) the decoys, which carry
  // a visible point's descriptor at a random place, get matched; with it
  // they never are.
  TriangulationSearchOptions loose;
  loose.epipolar_chi2 = 1e12;
  loose.epipole_min_distance2 = 0;
  loose.nn_ratio = 1.0;
  loose.check_orientation = false;
  int decoy_matches = 0;
  for (const KeypointPair& p :
       SearchForTriangulation(kf1_.keyframe, kf2_.keyframe, context_, loose)) {
    decoy_matches += kf1_.decoy_of[p.idx1] >= 0 || kf2_.decoy_of[p.idx2] >= 0;
  }
  EXPECT_GT(decoy_matches, 0);
  for (const KeypointPair& p :
       SearchForTriangulation(kf1_.keyframe, kf2_.keyframe, context_)) {
    EXPECT_LT(kf1_.decoy_of[p.idx1], 0);
    EXPECT_LT(kf2_.decoy_of[p.idx2], 0);
  }
}

TEST_F(TriangulationSearchTest, WrongRelativePoseFindsLittle) {
  // A keyframe pose rotated by 5 degrees moves every epipolar line away
  // from the true matches.
  Keyframe kf2 = kf2_.keyframe;
  kf2.cam_from_world =
      Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(5.0 * M_PI / 180,
                                                   Eigen::Vector3d::UnitX())),
              Eigen::Vector3d::Zero()) *
      kf2.cam_from_world;
  const size_t good =
      SearchForTriangulation(kf1_.keyframe, kf2_.keyframe, context_).size();
  const size_t bad = SearchForTriangulation(kf1_.keyframe, kf2, context_).size();
  EXPECT_LT(bad, good / 10);
}

TEST_F(TriangulationSearchTest, DisparityBoundKeepsTheNearPairsOnly) {
  const std::vector<KeypointPair> all =
      SearchForTriangulation(kf1_.keyframe, kf2_.keyframe, context_);
  auto disparity = [&](const KeypointPair& p) {
    const Keypoint& a = kf1_.keyframe.keypoints()[p.idx1];
    const Keypoint& b = kf2_.keyframe.keypoints()[p.idx2];
    return std::hypot(a.u - b.u, a.v - b.v);
  };
  std::vector<double> d;
  for (const KeypointPair& p : all) d.push_back(disparity(p));
  ASSERT_GT(d.size(), 10u);
  std::sort(d.begin(), d.end());
  // A bound between the shortest and the longest disparity found.
  TriangulationSearchOptions bounded;
  bounded.max_disparity_px = d[d.size() / 2];
  const std::vector<KeypointPair> near =
      SearchForTriangulation(kf1_.keyframe, kf2_.keyframe, context_, bounded);
  size_t expected_near = 0;
  for (double x : d) expected_near += x <= bounded.max_disparity_px;
  ASSERT_LT(expected_near, all.size());
  // Every pair kept is within the bound and was found without it (fewer
  // candidates may let a ratio test pass that failed before, so the
  // bounded search can also find pairs the unbounded one did not).
  std::set<std::pair<int, int>> unbounded;
  for (const KeypointPair& p : all) unbounded.insert({p.idx1, p.idx2});
  size_t kept = 0;
  for (const KeypointPair& p : near) {
    EXPECT_LE(disparity(p), bounded.max_disparity_px);
    EXPECT_EQ(kf1_.truth[p.idx1], kf2_.truth[p.idx2]) << "wrong match";
    kept += unbounded.count({p.idx1, p.idx2});
  }
  EXPECT_GE(kept, expected_near * 9 / 10);
  // A zero bound is no bound.
  TriangulationSearchOptions zero;
  zero.max_disparity_px = 0;
  EXPECT_EQ(SearchForTriangulation(kf1_.keyframe, kf2_.keyframe, context_, zero)
                .size(),
            all.size());
}

TEST_F(TriangulationSearchTest, DepthBoundKeepsTheFarPairsOnly) {
  const std::vector<KeypointPair> all =
      SearchForTriangulation(kf1_.keyframe, kf2_.keyframe, context_);
  // The depth in kf1 of the true point of a pair.
  auto depth = [&](const KeypointPair& p) {
    return (kf1_.keyframe.cam_from_world * world_.points[kf1_.truth[p.idx1]]).z();
  };
  std::vector<double> z;
  for (const KeypointPair& p : all) z.push_back(depth(p));
  ASSERT_GT(z.size(), 10u);
  std::sort(z.begin(), z.end());
  ASSERT_GT(z[z.size() / 2], 1.2 * z.front());
  TriangulationSearchOptions bounded;
  bounded.min_depth = z[z.size() / 2];
  const std::vector<KeypointPair> far =
      SearchForTriangulation(kf1_.keyframe, kf2_.keyframe, context_, bounded);
  std::set<std::pair<int, int>> unbounded;
  for (const KeypointPair& p : all) unbounded.insert({p.idx1, p.idx2});
  size_t kept = 0, well_beyond = 0;
  for (const KeypointPair& p : far) {
    EXPECT_EQ(kf1_.truth[p.idx1], kf2_.truth[p.idx2]) << "wrong match";
    // Nearer points pass only within the epipolar band's slack.
    EXPECT_GT(depth(p), 0.8 * bounded.min_depth);
    if (depth(p) >= 1.1 * bounded.min_depth) kept += unbounded.count({p.idx1, p.idx2});
  }
  for (double x : z) well_beyond += x >= 1.1 * bounded.min_depth;
  ASSERT_GT(well_beyond, 0u);
  EXPECT_GE(kept, well_beyond * 9 / 10);
  EXPECT_LT(far.size(), all.size());
}

TEST(TriangulationSearchOptions, Check) {
  TriangulationSearchOptions o;
  EXPECT_TRUE(o.Check());
  o.nn_ratio = 0;
  EXPECT_FALSE(o.Check());
  o = TriangulationSearchOptions();
  o.epipolar_chi2 = -1;
  EXPECT_FALSE(o.Check());
  o = TriangulationSearchOptions();
  o.max_disparity_px = -1;
  EXPECT_FALSE(o.Check());
  o = TriangulationSearchOptions();
  o.min_depth = -1;
  EXPECT_FALSE(o.Check());
}

}  // namespace
}  // namespace slamdb
