// Self-calibration of the pinhole intrinsics: one global bundle adjustment
// over keyframe poses, map points and the camera's fx, fy, cx, cy (and, when
// asked, its radial distortion k1, k2) together (COLMAP's mapper with
// ba_refine_focal_length / ba_refine_principal_point /
// ba_refine_extra_params).
//
// Why: a monocular map inherits every error of the calibration it is given.
// On kitti00_200 the dataset's intrinsics (fx = fy = 718.856) make the scale
// of the map grow by 7% through the turn; COLMAP's own SIFT reconstruction
// with those intrinsics fixed drifts the same way, and with them refined it
// does not (see the forward-SLAM issue's note). The refinement uses image
// measurements only, never ground truth.
//
// The residual is in image (distorted) pixels: the point is projected by the
// pose, distorted with the camera's k1 k2 (fixed or free) and fixed p1 p2 k3
// (k3 k4 of a fisheye), then mapped by the free K, and compared with the keypoint where it was detected. It is
// weighted by the octave's information (as BundleAdjust) under a Huber loss.
//
// Gauge: the pose with the lowest id is held constant, and so is the largest
// component of the translation of the second-lowest (scale); all else is
// free.
//
// Pure function: no state, single-threaded Ceres, same input -> same output.
#pragma once

#include <cmath>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "geometry/camera.h"
#include "geometry/rigid3.h"
#include "scene/types.h"

namespace slamdb {

// One observation: point `point_id` detected at `image_uv` (pixels as the
// sensor saw them, before undistortion) in the image of pose `pose_id`.
struct IntrinsicsObservation {
  frame_t pose_id = kInvalidFrameId;
  point3d_t point_id = kInvalidPoint3dId;
  Eigen::Vector2d image_uv = Eigen::Vector2d::Zero();
  int octave = 0;
};

struct IntrinsicsRefinementProblem {
  std::unordered_map<frame_t, Rigid3d> poses;  // cam_from_world.
  std::unordered_map<point3d_t, Eigen::Vector3d> points;
  std::vector<IntrinsicsObservation> observations;
};

struct IntrinsicsRefinementOptions {
  double scale_factor = 1.2;  // Pyramid scale: sigma = scale_factor^octave.
  double huber_delta = std::sqrt(5.991);
  // Observations whose final weighted squared error exceeds this are counted
  // as outliers (they stay in the optimization under the Huber loss).
  double chi2_threshold = 5.991;
  int max_iterations = 100;
  // What is free besides the focal length fx. The aspect ratio fy / fx is
  // not determined when the camera moves in a plane and turns only about
  // that plane's normal (a car): scaling fy and the points' heights together
  // changes no projection. Pixels are square on nearly every camera, so it
  // stays the given one by default (COLMAP's SIMPLE_PINHOLE keeps it 1).
  bool refine_aspect_ratio = false;
  bool refine_principal_point = true;
  // The radial distortion k1, k2 (of either model; the other coefficients
  // stay). kitti00_200's rectified images are not free of it: COLMAP's own
  // SIFT reconstruction of its turn (frames 80-140, fx fixed at the
  // dataset's 718.856) refines k1 = 0.026, k2 = -0.011 (12 px at the
  // image's sides), and with them neither COLMAP's map nor slamdb's keeps the
  // 7% scale change through the turn (docs/usage.md).
  bool refine_radial_distortion = false;
  // The solve fails with fewer poses or observations than these (the focal
  // length of a handful of views is not determined).
  int min_poses = 3;
  int min_observations = 100;

  bool Check() const;
};

struct IntrinsicsRefinementResult {
  bool success = false;
  // Why it failed: "too few poses", "too few observations", "the first pose
  // observes nothing", "solver failed: ...".
  std::string failure;
  Camera camera;  // The input camera with fx, fy, cx, cy (and k1, k2) refined.
  std::unordered_map<frame_t, Rigid3d> poses;
  std::unordered_map<point3d_t, Eigen::Vector3d> points;
  // Taking part: the point is in front of the camera and seen by >= 2 poses.
  int num_observations = 0;
  int num_inliers = 0;       // Of those, passing chi2_threshold at the end.
  // Root mean square image distance in pixels (unweighted) of the inliers
  // of the end, under the input and under the refined parameters.
  double initial_rms_px = 0;
  double final_rms_px = 0;
  int num_iterations = 0;
  bool converged = false;  // Ceres stopped on a tolerance, not a limit.
  // Standard deviations (pixels) of the refined values from the covariance
  // at the solution, with the observations' octave weights as their
  // information; 0 for what was held. has_sigmas is false when the
  // covariance could not be computed (rank deficient).
  bool has_sigmas = false;
  double fx_sigma = 0, fy_sigma = 0, cx_sigma = 0, cy_sigma = 0;
  double k1_sigma = 0, k2_sigma = 0;
};

// Throws CheckError if !options.Check() or the camera is invalid.
IntrinsicsRefinementResult RefineIntrinsics(
    const IntrinsicsRefinementProblem& problem, const Camera& camera,
    const IntrinsicsRefinementOptions& options = IntrinsicsRefinementOptions());

}  // namespace slamdb
