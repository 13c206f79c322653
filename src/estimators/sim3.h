// The similarity between two keyframes of a monocular map (ORB-SLAM's
// Sim3Solver): from map points matched between keyframe 1 and keyframe 2,
// each known in both cameras' frames, RANSAC over minimal samples of 3
// (Umeyama's closed form, geometry/align.h), with inliers by reprojection in
// both images; then a least-squares fit on the inliers (re-classified, a few
// rounds), and a refinement of the reprojection errors: the 3-D fit alone
// weighs the noisy depths of monocular points, and gets the scale wrong by a
// few percent. Loop closing and map merging use it: the points of keyframe 2's
// map, moved by the Sim(3), land on keyframe 1's.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "geometry/rigid3.h"

namespace slamdb {

struct Sim3Correspondence {
  Eigen::Vector3d point1;  // In camera 1's frame.
  Eigen::Vector3d point2;  // In camera 2's frame.
  Eigen::Vector2d pixel1;  // Observed (undistorted) in image 1.
  Eigen::Vector2d pixel2;  // Observed in image 2.
  // Variance of the pixel measurements (scale_factor^(2 octave)).
  double sigma2_1 = 1;
  double sigma2_2 = 1;
};

struct Sim3Options {
  // chi2 threshold per image (ORB-SLAM: 9.210, 99% of 2 DoF).
  double inlier_chi2 = 9.210;
  // Fewer inliers: failure (ORB-SLAM: 20).
  int min_inliers = 20;
  int max_iterations = 300;
  double confidence = 0.99;
  int refinement_rounds = 3;
  // Then a least-squares refinement of the reprojection errors in both
  // images over the inliers (Huber at the inlier threshold; ORB-SLAM's
  // OptimizeSim3), inliers re-classified after it; 0 iterations: none.
  int reprojection_iterations = 10;
  uint64_t random_seed = 7;

  bool Check() const;
};

struct Sim3Result {
  bool success = false;
  Sim3d cam1_from_cam2;  // x1 = S * x2.
  int num_inliers = 0;
  std::vector<char> inlier_mask;
};

// One pixel of a world point in one of several views (RefineSim3InViews).
struct Sim3ViewObservation {
  Eigen::Vector3d point;  // In the world the Sim(3) maps from.
  int view = 0;           // Index into view_from_view0.
  Eigen::Vector2d pixel;  // Observed (undistorted).
  double sigma2 = 1;      // Variance of the pixel (scale_factor^(2 octave)).
};

// Refines S (x_view0 = S * x_world) on the reprojection of fixed world points
// into views rigidly tied to view 0 (x_view = view_from_view0[v] * x_view0,
// view_from_view0[0] the identity): the matches of a candidate map's points
// in a keyframe and its neighbours (map merging). One view leaves the scale
// unobservable (scaling S about the camera projects the same), so with
// observations in view 0 only the scale stays fixed. Huber loss at
// sqrt(huber_chi2) in sigma units. Returns `initial` when Ceres fails.
// Precondition: K has positive focal lengths; every view index is valid.
Sim3d RefineSim3InViews(const std::vector<Sim3ViewObservation>& observations,
                        const std::vector<Rigid3d>& view_from_view0, const Eigen::Matrix3d& K,
                        double huber_chi2, int iterations, const Sim3d& initial);

// Precondition: K has positive focal lengths.
Sim3Result EstimateSim3(const std::vector<Sim3Correspondence>& correspondences,
                        const Eigen::Matrix3d& K, const Sim3Options& options);

}  // namespace slamdb
