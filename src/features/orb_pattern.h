// Internal to features: the fixed rBRIEF sampling pattern.
#pragma once

#include <cstdint>

namespace slamdb {
namespace internal {

// Number of binary tests (bits) of an ORB descriptor.
constexpr int kOrbPatternTests = 256;

// Test i compares the smoothed intensity at (x1, y1) = (p[i][0], p[i][1])
// with the one at (x2, y2) = (p[i][2], p[i][3]), offsets in level pixels
// from the keypoint before rotation by its orientation; bit i is set when
// I(x1, y1) < I(x2, y2). Every offset lies in [-13, 12]. Immutable.
extern const int8_t kOrbPattern31[kOrbPatternTests][4];

}  // namespace internal
}  // namespace slamdb
