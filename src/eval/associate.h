// Association of two timestamp lists, as TUM's associate.py: every pair with
// |a - b| < max_difference is a candidate; candidates are accepted greedily by
// increasing difference, each timestamp in at most one pair.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

namespace slamdb {

// Returns (index into `first`, index into `second`) pairs ordered by `first`'s
// timestamps. Neither list needs to be sorted; ties in the difference are
// broken by the lower index in `first`, then in `second`, so the result is
// deterministic. Precondition: max_difference > 0.
std::vector<std::pair<size_t, size_t>> AssociateTimestamps(
    const std::vector<double>& first, const std::vector<double>& second,
    double max_difference);

// Pairs of one sorted timestamp list `delta` seconds apart (TUM's
// evaluate_rpe --fixed_delta): each i with the j whose time is closest to
// times[i] + delta, kept when j > i and |times[j] - times[i] - delta| <=
// max(half the median interval, max_difference), so that pairs never span
// a gap. Returns (i, j) by increasing i. Preconditions: `times` ascending,
// delta > 0, max_difference > 0.
std::vector<std::pair<size_t, size_t>> PairsAtDelta(
    const std::vector<double>& times, double delta, double max_difference);

}  // namespace slamdb
