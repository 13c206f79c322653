#include "eval/associate.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <tuple>

#include "eval/median.h"
#include "util/check.h"

namespace slamdb {

std::vector<std::pair<size_t, size_t>> AssociateTimestamps(
    const std::vector<double>& first, const std::vector<double>& second,
    double max_difference) {
  THROW_CHECK_GT(max_difference, 0.0);
  // Indices of `second` sorted by time, to find each candidate window by
  // binary search instead of comparing all pairs.
  std::vector<size_t> order(second.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return std::tie(second[a], a) < std::tie(second[b], b);
  });

  std::vector<std::tuple<double, size_t, size_t>> candidates;
  for (size_t i = 0; i < first.size(); ++i) {
    auto it =
        std::lower_bound(order.begin(), order.end(), first[i] - max_difference,
                         [&](size_t j, double t) { return second[j] < t; });
    for (; it != order.end() && second[*it] <= first[i] + max_difference;
         ++it) {
      const double diff = std::abs(first[i] - second[*it]);
      if (diff < max_difference) candidates.emplace_back(diff, i, *it);
    }
  }
  std::sort(candidates.begin(), candidates.end());

  std::vector<bool> first_used(first.size(), false);
  std::vector<bool> second_used(second.size(), false);
  std::vector<std::pair<size_t, size_t>> matches;
  for (const auto& [diff, i, j] : candidates) {
    if (first_used[i] || second_used[j]) continue;
    first_used[i] = second_used[j] = true;
    matches.emplace_back(i, j);
  }
  std::sort(matches.begin(), matches.end(), [&](const auto& a, const auto& b) {
    return std::tie(first[a.first], a.first) <
           std::tie(first[b.first], b.first);
  });
  return matches;
}

std::vector<std::pair<size_t, size_t>> PairsAtDelta(
    const std::vector<double>& times, double delta, double max_difference) {
  THROW_CHECK_GT(delta, 0.0);
  THROW_CHECK_GT(max_difference, 0.0);
  std::vector<std::pair<size_t, size_t>> pairs;
  if (times.size() < 2) return pairs;
  std::vector<double> intervals;
  for (size_t i = 1; i < times.size(); ++i) {
    intervals.push_back(times[i] - times[i - 1]);
  }
  const double tolerance = std::max(0.5 * Median(std::move(intervals)), max_difference);
  for (size_t i = 0; i < times.size(); ++i) {
    const double target = times[i] + delta;
    // Closest timestamp to target: the first one >= target or its predecessor.
    size_t j = std::lower_bound(times.begin(), times.end(), target) - times.begin();
    if (j == times.size() || (j > 0 && target - times[j - 1] <= times[j] - target)) {
      --j;
    }
    if (j <= i || std::abs(times[j] - target) > tolerance) continue;
    pairs.emplace_back(i, j);
  }
  return pairs;
}

}  // namespace slamdb
