// Consecutive windows over n items, for per-window fits (window scales of a
// trajectory in eval/ and in the COLMAP check).
//
// Thread safety: a pure function.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace slamdb {

struct IndexSpan {
  size_t first = 0;
  size_t count = 0;
};

// [0, n) cut into windows of `window` (> 0) items in order; a remainder
// shorter than half a window joins the last window instead of standing alone.
inline std::vector<IndexSpan> WindowSpans(size_t n, size_t window) {
  std::vector<IndexSpan> spans;
  if (window == 0) return spans;
  for (size_t first = 0; first < n; first += window) {
    size_t count = std::min(window, n - first);
    const size_t rest = n - (first + count);
    if (rest > 0 && rest < (window + 1) / 2) count = n - first;
    spans.push_back({first, count});
    if (first + count == n) break;
  }
  return spans;
}

}  // namespace slamdb
