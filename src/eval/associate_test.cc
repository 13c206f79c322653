#include "eval/associate.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <tuple>

#include "util/check.h"

namespace slamdb {
namespace {

using Pairs = std::vector<std::pair<size_t, size_t>>;

// TUM associate.py written out literally: all candidates, sorted by
// difference, accepted greedily, then sorted by the first timestamp.
Pairs BruteForceAssociate(const std::vector<double>& a,
                          const std::vector<double>& b, double max_diff) {
  std::vector<std::tuple<double, size_t, size_t>> candidates;
  for (size_t i = 0; i < a.size(); ++i) {
    for (size_t j = 0; j < b.size(); ++j) {
      if (std::abs(a[i] - b[j]) < max_diff)
        candidates.emplace_back(std::abs(a[i] - b[j]), i, j);
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<bool> used_a(a.size()), used_b(b.size());
  Pairs out;
  for (const auto& [d, i, j] : candidates) {
    if (used_a[i] || used_b[j]) continue;
    used_a[i] = used_b[j] = true;
    out.emplace_back(i, j);
  }
  std::sort(out.begin(), out.end(), [&](const auto& x, const auto& y) {
    return std::tie(a[x.first], x.first) < std::tie(a[y.first], y.first);
  });
  return out;
}

TEST(AssociateTimestamps, IdenticalAndShiftedStamps) {
  std::vector<double> gt, shifted_in, shifted_out;
  for (int i = 0; i < 50; ++i) {
    gt.push_back(100.0 + i / 30.0);
    shifted_in.push_back(gt.back() + 0.015);
    shifted_out.push_back(gt.back() + 0.025);
  }
  const Pairs same = AssociateTimestamps(gt, gt, 0.02);
  ASSERT_EQ(same.size(), gt.size());
  for (size_t i = 0; i < same.size(); ++i)
    EXPECT_EQ(same[i], std::make_pair(i, i));
  // 0.015 s is within 0.02 s of its own frame (and 0.018 s from the next one,
  // which is further): one-to-one identity.
  const Pairs in = AssociateTimestamps(shifted_in, gt, 0.02);
  ASSERT_EQ(in.size(), gt.size());
  for (size_t i = 0; i < in.size(); ++i) EXPECT_EQ(in[i], std::make_pair(i, i));
  // 0.025 s from its own frame, 0.0083 s from the next: each matches the
  // next ground-truth frame, the last one matches nothing.
  const Pairs out = AssociateTimestamps(shifted_out, gt, 0.02);
  ASSERT_EQ(out.size(), gt.size() - 1);
  for (size_t i = 0; i < out.size(); ++i)
    EXPECT_EQ(out[i], std::make_pair(i, i + 1));
  // Beyond max_difference from every frame: nothing.
  std::vector<double> far;
  for (double t : gt) far.push_back(t + 1000);
  EXPECT_TRUE(AssociateTimestamps(far, gt, 0.02).empty());
  EXPECT_TRUE(AssociateTimestamps({}, gt, 0.02).empty());
}

TEST(AssociateTimestamps, GreedyOneToOne) {
  // 0.011 is closer to 0.01 than 0.0 is, so 0.0 stays unmatched even though
  // it is within max_difference of 0.01.
  EXPECT_EQ(AssociateTimestamps({0.0, 0.011}, {0.01}, 0.02), (Pairs{{1, 0}}));
  // The difference bound is exclusive, as in associate.py.
  EXPECT_TRUE(AssociateTimestamps({0.0}, {0.5}, 0.5).empty());
  // Unsorted input: pairs come out ordered by the first list's timestamps.
  EXPECT_EQ(AssociateTimestamps({3.0, 1.0, 2.0}, {2.001, 0.999, 3.0}, 0.02),
            (Pairs{{1, 1}, {2, 0}, {0, 2}}));
  EXPECT_THROW(AssociateTimestamps({0.0}, {0.0}, 0.0), CheckError);
}

TEST(AssociateTimestamps, MatchesBruteForceAssociatePy) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> jitter(-0.03, 0.03);
  std::bernoulli_distribution keep(0.8);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> a, b;
    for (int i = 0; i < 300; ++i) {
      if (keep(rng)) a.push_back(i * 0.033 + jitter(rng));
      if (keep(rng)) b.push_back(i * 0.033 + jitter(rng));
    }
    std::shuffle(a.begin(), a.end(), rng);
    EXPECT_EQ(AssociateTimestamps(a, b, 0.02), BruteForceAssociate(a, b, 0.02));
  }
}

}  // namespace
}  // namespace slamdb
