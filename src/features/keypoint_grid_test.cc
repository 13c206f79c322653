#include "features/keypoint_grid.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "util/check.h"

namespace slamdb {
namespace {

// Uniform double in [lo, hi) from raw mt19937 output (portable, unlike the
// standard distributions).
double Uniform(std::mt19937* rng, double lo, double hi) {
  return lo + (hi - lo) * ((*rng)() / 4294967296.0);
}

std::vector<int> BruteForce(const std::vector<Keypoint>& keypoints, double u,
                            double v, double r, int min_octave,
                            int max_octave) {
  std::vector<int> found;
  for (int i = 0; i < static_cast<int>(keypoints.size()); ++i) {
    const Keypoint& kp = keypoints[i];
    if (min_octave >= 0 && kp.octave < min_octave) continue;
    if (max_octave >= 0 && kp.octave > max_octave) continue;
    if ((kp.u - u) * (kp.u - u) + (kp.v - v) * (kp.v - v) <= r * r) {
      found.push_back(i);
    }
  }
  return found;
}

TEST(KeypointGridTest, MatchesBruteForce) {
  std::mt19937 rng(42);
  std::vector<Keypoint> keypoints(2000);
  for (Keypoint& kp : keypoints) {
    // Undistorted positions may fall outside the image.
    kp.u = static_cast<float>(Uniform(&rng, -60, 800));
    kp.v = static_cast<float>(Uniform(&rng, -40, 520));
    kp.octave = static_cast<int>(rng() % 8);
  }
  const KeypointGrid grid(keypoints);
  EXPECT_EQ(grid.NumKeypoints(), 2000);
  int total = 0;
  for (int q = 0; q < 300; ++q) {
    const double u = Uniform(&rng, -100, 850);
    const double v = Uniform(&rng, -100, 600);
    const double r = Uniform(&rng, 0, 60);
    const int min_octave = static_cast<int>(rng() % 10) - 2;
    const int max_octave = static_cast<int>(rng() % 10) - 2;
    const std::vector<int> found =
        grid.FeaturesInArea(u, v, r, min_octave, max_octave);
    EXPECT_EQ(found, BruteForce(keypoints, u, v, r, min_octave, max_octave))
        << "query " << q;
    total += static_cast<int>(found.size());
  }
  EXPECT_GT(total, 500);  // The queries did find things.
}

TEST(KeypointGridTest, RadiusIsEuclideanAndInclusive) {
  std::vector<Keypoint> keypoints(3);
  keypoints[0].u = 100, keypoints[0].v = 100;
  keypoints[1].u = 110, keypoints[1].v = 100;  // 10 px away.
  keypoints[2].u = 107, keypoints[2].v = 107;  // 9.9 px away, in the square.
  const KeypointGrid grid(keypoints, 4.0);
  EXPECT_EQ(grid.FeaturesInArea(100, 100, 10), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(grid.FeaturesInArea(100, 100, 9.95), (std::vector<int>{0, 2}));
  EXPECT_EQ(grid.FeaturesInArea(100, 100, 9.8), (std::vector<int>{0}));
  EXPECT_TRUE(grid.FeaturesInArea(500, 500, 50).empty());
  EXPECT_TRUE(grid.FeaturesInArea(-500, 100, 50).empty());
  EXPECT_TRUE(grid.FeaturesInArea(100, 100, -1).empty());
}

TEST(KeypointGridTest, OctaveBounds) {
  std::vector<Keypoint> keypoints(5);
  for (int i = 0; i < 5; ++i) {
    keypoints[i].u = 50 + i;
    keypoints[i].v = 50;
    keypoints[i].octave = i;
  }
  const KeypointGrid grid(keypoints);
  EXPECT_EQ(grid.FeaturesInArea(52, 50, 5, 1, 3), (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(grid.FeaturesInArea(52, 50, 5, 3, -1), (std::vector<int>{3, 4}));
  EXPECT_EQ(grid.FeaturesInArea(52, 50, 5, -1, 0), (std::vector<int>{0}));
  EXPECT_EQ(grid.FeaturesInArea(52, 50, 5, 2, 2), (std::vector<int>{2}));
}

TEST(KeypointGridTest, EmptyAndDegenerate) {
  const KeypointGrid empty(std::vector<Keypoint>{});
  EXPECT_EQ(empty.NumKeypoints(), 0);
  EXPECT_TRUE(empty.FeaturesInArea(0, 0, 100).empty());
  const KeypointGrid unset;
  EXPECT_TRUE(unset.FeaturesInArea(0, 0, 100).empty());
  // All keypoints at one spot, and one far outlier.
  std::vector<Keypoint> keypoints(4);
  keypoints[3].u = 1e7;
  const KeypointGrid grid(keypoints);
  EXPECT_EQ(grid.FeaturesInArea(0, 0, 1), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(grid.FeaturesInArea(1e7, 0, 1), (std::vector<int>{3}));
  EXPECT_THROW(KeypointGrid(keypoints, 0.0), CheckError);
}

}  // namespace
}  // namespace slamdb
