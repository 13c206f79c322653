// Sim(3) pose-graph optimization (ORB-SLAM's OptimizeEssentialGraph): the
// poses of a monocular map's keyframes as similarities, and relative
// similarities between pairs of them (edges), the odometry the map holds and
// the loops that contradict it; Levenberg-Marquardt (Ceres) spreads a loop's
// correction, scale drift included, over the graph. Each pose is a
// quaternion, a translation and a log scale; an edge's residual is the
// tangent of the difference between the measured and the current relative
// similarity (rotation vector, translation, log scale), weighted.
#pragma once

#include <vector>

#include "geometry/rigid3.h"

namespace slamdb {

struct PoseGraphEdge {
  int i = 0, j = 0;
  // Measured x_i = S * x_j (camera i from camera j).
  Sim3d i_from_j;
  double weight = 1;  // Multiplies the residual.
};

struct PoseGraphOptions {
  int max_iterations = 20;  // ORB-SLAM: 20.

  bool Check() const { return max_iterations >= 1; }
};

struct PoseGraphSummary {
  bool solved = false;  // Ceres ran and returned a usable solution.
  double initial_cost = 0;
  double final_cost = 0;
  int iterations = 0;
};

// `poses[k]` is camera k from world, changed in place; poses listed in
// `fixed` stay as they are (at least one should, for the gauge). Edge
// indices must be in range (CheckError otherwise).
PoseGraphSummary OptimizePoseGraph(const std::vector<PoseGraphEdge>& edges,
                                   const std::vector<int>& fixed,
                                   const PoseGraphOptions& options,
                                   std::vector<Sim3d>* poses);

}  // namespace slamdb
