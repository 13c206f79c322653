// Least-squares alignment of corresponding 3-D point sets (Umeyama 1991):
// the similarity (or rigid) transform T minimizing sum_i |dst_i - T * src_i|^2.
// Trajectory evaluation uses it to map estimated camera positions onto the
// ground truth.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "geometry/rigid3.h"

namespace slamdb {

enum class AlignmentType {
  kSim3,  // Rotation, translation and scale (monocular results).
  kSE3,   // Rotation and translation; the scale is fixed to 1.
};

// Returns dst_from_src with dst_i ~ T * src_i, or nullopt when the problem is
// degenerate: fewer than 3 pairs, or either set all (numerically) equal or
// collinear, so that the rotation is not determined.
// Precondition: src.size() == dst.size() (a CheckError otherwise).
std::optional<Sim3d> AlignPointSets(const std::vector<Eigen::Vector3d>& src,
                                    const std::vector<Eigen::Vector3d>& dst,
                                    AlignmentType type = AlignmentType::kSim3);

}  // namespace slamdb
