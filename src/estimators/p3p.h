// Minimal absolute pose: the camera poses that map three world points onto
// three viewing rays (Persson and Nordberg, "Lambda Twist: An Accurate Fast
// Robust Perspective Three Point (P3P) Solver", ECCV 2018).
//
// Replaces OpenCV's solveP3P inside PnP RANSAC: on vamr_desk's recovery it
// cost ~145k instructions per call (array wrappers, allocations, Rodrigues
// conversions), most of the time the recovery worker spent in PnP.
//
// Pure function; no allocation beyond the output.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "geometry/rigid3.h"

namespace slamdb {

// The poses cam_from_world with rays[i] ~ cam_from_world * points[i] at a
// positive depth (rays need not be unit length). At most four; none for a
// degenerate configuration (collinear or coincident points, parallel rays).
// Each pose satisfies the three correspondences to numerical precision
// after a few Gauss-Newton steps on the depths.
std::vector<Rigid3d> SolveP3P(const std::array<Eigen::Vector3d, 3>& rays,
                              const std::array<Eigen::Vector3d, 3>& points);

}  // namespace slamdb
