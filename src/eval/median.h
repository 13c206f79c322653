// The median of a list of values, as every figure of the eval layer uses it.
#pragma once

#include <algorithm>
#include <vector>

#include "util/check.h"

namespace slamdb {

// The middle value, or the mean of the two middle values for an even count.
// Precondition: !values.empty() (a CheckError otherwise).
inline double Median(std::vector<double> values) {
  THROW_CHECK(!values.empty());
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(values.begin(), values.begin() + mid));
}

}  // namespace slamdb
