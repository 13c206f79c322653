// TUM trajectory files: "timestamp tx ty tz qx qy qz qw" per line, '#'
// comments, camera-to-world (world_from_cam) poses.
#pragma once

#include <string>
#include <vector>

#include "geometry/rigid3.h"

namespace slamdb {

struct StampedPose {
  double timestamp = 0;
  Rigid3d world_from_cam;
};

// Reads a TUM trajectory; quaternions are normalized. Throws InputError
// naming the file and line for malformed rows (wrong field count,
// non-numeric/NaN values, zero quaternion, timestamp not after the previous
// row's).
std::vector<StampedPose> ReadTumTrajectory(const std::string& path);

// Writes with full precision (%.9f), each header_comment line as "# line",
// atomically (no half-written file on failure). Poses must be finite.
void WriteTumTrajectory(const std::string& path,
                        const std::vector<StampedPose>& poses,
                        const std::string& header_comment = "");

}  // namespace slamdb
