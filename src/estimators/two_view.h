// Monocular two-view initialization in the manner of ORB-SLAM's Initializer
// (ORB-SLAM2 Initializer.cc, ORB-SLAM3 TwoViewReconstruction.cc):
//
//  1. A homography (normalized DLT on 4-point samples) and a fundamental
//     matrix (normalized 8-point) are found by RANSAC on the same budget of
//     random samples, each scored with ORB-SLAM's chi-square rule on
//     symmetric transfer errors (H: 5.991 per image; F: point-to-epipolar-line
//     distance, 3.841 per image, scored against 5.991).
//  2. The homography is chosen when RH = SH / (SH + SF) > min_homography_ratio.
//  3. The chosen model is decomposed into motion hypotheses (8 from H by
//     Faugeras' method, 4 from E = K^T F K); each hypothesis triangulates the
//     model inliers and counts the points consistent with it (reprojection
//     error below the threshold in both images, positive depth in both unless
//     the point's parallax is too small for its depth sign to mean anything).
//  4. The best hypothesis is accepted only when it is a clear winner with
//     enough consistent points, enough parallax and enough triangulated
//     points; otherwise the result names the reason.
//
// The world frame is the reference camera; the current camera's translation
// has unit norm. Nothing is rescaled (no median depth 1) and nothing is
// bundle adjusted: the caller does both. Pure, deterministic for a given seed,
// thread-safe.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "geometry/rigid3.h"

namespace slamdb {

// One putative correspondence: undistorted pixel coordinates in the reference
// image (first) and in the current image (second).
using PixelMatch = std::pair<Eigen::Vector2d, Eigen::Vector2d>;

struct TwoViewOptions {
  // Fewer matches than this fail with kTooFewMatches (ORB-SLAM's tracker asks
  // for 100). Never below 8, the fundamental matrix's sample size.
  int min_num_matches = 100;
  // RANSAC samples drawn for each of H and F (a fixed budget, as ORB-SLAM).
  int ransac_iterations = 200;
  uint64_t random_seed = 0;
  // Refits of each model on its inliers after sampling (kept only when the
  // ORB-SLAM score improves). 0 gives ORB-SLAM's plain RANSAC.
  int num_local_refinements = 3;
  // Keypoint position noise, in pixels.
  double sigma_px = 1.0;
  // Chi-square thresholds of the model scores (ORB-SLAM's constants).
  double homography_chi2 = 5.991;
  double fundamental_chi2 = 3.841;
  double score_chi2 = 5.991;
  // The homography is reconstructed when RH exceeds this (ORB-SLAM2: 0.40,
  // ORB-SLAM3: 0.50).
  double min_homography_ratio = 0.40;
  // A triangulated point is consistent when its squared reprojection error is
  // below reproj_chi2 * sigma_px^2 in both images (ORB-SLAM: 4 sigma^2).
  double reproj_chi2 = 4.0;
  // Below this parallax a point's depth sign is not checked and the point is
  // not triangulated (ORB-SLAM: cos parallax 0.99998, about 0.36 degrees).
  double min_point_parallax_deg = 0.3624;
  // At least min_num_triangulated consistent points must reach this parallax.
  double min_parallax_deg = 1.0;
  int min_num_triangulated = 50;
  // The winner needs at least this fraction of the model inliers consistent.
  double min_consistent_ratio = 0.9;
  // The runner-up hypothesis must have fewer than this fraction of the
  // winner's consistent points (ORB-SLAM: 0.75 for H, 0.7 for F).
  double max_second_best_ratio = 0.75;

  bool Check() const;
};

enum class TwoViewModel {
  kNone,
  kHomography,
  kFundamental,
};

enum class TwoViewFailure {
  kNone,            // Success.
  kTooFewMatches,   // Fewer than min_num_matches matches.
  kNoParallax,      // Rotation only (or no motion): too little parallax.
  kAmbiguous,       // Two motion hypotheses explain the inliers alike.
  kTooFewPoints,    // Too few inliers, consistent or triangulated points.
};

// "none", "too_few_matches", "no_parallax", "ambiguous", "too_few_points".
std::string TwoViewFailureName(TwoViewFailure failure);
// "none", "homography", "fundamental".
std::string TwoViewModelName(TwoViewModel model);

struct TwoViewResult {
  bool success = false;
  TwoViewFailure failure = TwoViewFailure::kNone;
  // The model reconstructed (set once both RANSACs ran, also on failure).
  TwoViewModel model = TwoViewModel::kNone;
  // RH = SH / (SH + SF); 0 when both scores are 0.
  double homography_ratio = 0.0;
  double homography_score = 0.0;
  double fundamental_score = 0.0;
  int num_homography_inliers = 0;
  int num_fundamental_inliers = 0;
  // Best models in pixel coordinates: cur ~ H * ref, cur^T F ref = 0.
  Eigen::Matrix3d homography = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d fundamental = Eigen::Matrix3d::Zero();

  // The current camera with the reference camera at identity; the
  // translation has unit norm. Identity unless success.
  Rigid3d cam_from_world;

  // One entry per match. inlier_mask: inlier of the chosen model.
  // triangulated: accepted 3-D point (only on success). points3d: that point
  // in the reference (world) frame, zero where not triangulated.
  std::vector<char> inlier_mask;
  std::vector<char> triangulated;
  std::vector<Eigen::Vector3d> points3d;
  int num_inliers = 0;
  int num_triangulated = 0;

  // Hypothesis diagnostics: consistent points of the best and second-best
  // hypotheses, and the parallax reached by min_num_triangulated consistent
  // points of the best (degrees); set whenever hypotheses were evaluated.
  int best_num_consistent = 0;
  int second_best_num_consistent = 0;
  double parallax_deg = 0.0;

  // Medians over the triangulated points (only on success): depth in the
  // reference camera (unit: the baseline) and parallax in degrees.
  double median_depth = 0.0;
  double median_parallax_deg = 0.0;
};

// Initializes from matched undistorted pixels between a reference and a
// current frame seen by the pinhole `K`. Expected failures are reported in the
// result, never thrown. Precondition: options.Check() and K a pinhole matrix
// with positive focal lengths (CheckError otherwise).
TwoViewResult InitializeTwoView(const std::vector<PixelMatch>& matches,
                                const Eigen::Matrix3d& K,
                                const TwoViewOptions& options = TwoViewOptions());

// Normalized DLT homography with points2 ~ H * points1, from >= 4 pairs
// (least squares beyond 4), scaled to unit Frobenius norm. nullopt when the
// configuration is degenerate (e.g. 3 collinear points among 4).
// Precondition: points1.size() == points2.size().
std::optional<Eigen::Matrix3d> EstimateHomography(
    const std::vector<Eigen::Vector2d>& points1,
    const std::vector<Eigen::Vector2d>& points2);

// Normalized 8-point fundamental matrix with points2^T F points1 = 0, from
// >= 8 pairs, rank 2 enforced, unit Frobenius norm. nullopt when fewer than
// 8 pairs or not finite. Precondition: points1.size() == points2.size().
std::optional<Eigen::Matrix3d> EstimateFundamental(
    const std::vector<Eigen::Vector2d>& points1,
    const std::vector<Eigen::Vector2d>& points2);

// The 4 motion hypotheses cur_from_ref of an essential matrix (R1, t),
// (R2, t), (R1, -t), (R2, -t), with |t| = 1.
std::array<Rigid3d, 4> DecomposeEssential(const Eigen::Matrix3d& E);

// The 8 motion hypotheses cur_from_ref (unit translation) of a pixel
// homography H (cur ~ H * ref) under intrinsics K, by Faugeras' SVD method as
// in ORB-SLAM. Empty when two singular values of K^-1 H K coincide (ratio
// below 1.00001): no translation, or translation along the plane normal.
std::vector<Rigid3d> DecomposeHomography(const Eigen::Matrix3d& H,
                                         const Eigen::Matrix3d& K);

}  // namespace slamdb
