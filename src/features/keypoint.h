// A detected feature and the descriptor size (plain values, stored as blobs).
#pragma once

#include <cstdint>

namespace slamdb {

// (u, v) is the undistorted pixel position under the camera's ideal pinhole
// K; (raw_u, raw_v) is where it was detected in the (distorted) image.
// Database blob layout: 6 x float32 per keypoint, see schema/slamdb.sql.
struct Keypoint {
  float u = 0, v = 0;
  float raw_u = 0, raw_v = 0;
  float angle_deg = 0;  // ORB orientation, [0, 360).
  int octave = 0;       // Pyramid level; scale = scale_factor^octave.
};

// ORB descriptors: 32 bytes (256 bits) per keypoint, row-major.
constexpr int kDescriptorBytes = 32;

}  // namespace slamdb
