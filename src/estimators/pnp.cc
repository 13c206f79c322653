#include "estimators/pnp.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "estimators/bundle_adjustment.h"
#include "estimators/cost_functions.h"
#include "estimators/p3p.h"
#include "estimators/ransac.h"
#include "util/check.h"

namespace slamdb {
namespace {

// The RANSAC estimator (see ransac.h) of cam_from_world from 2D-3D
// correspondences: P3P on minimal samples; squared pixel reprojection errors
// (one per correspondence, +infinity behind the camera) as residuals.
class P3PEstimator {
 public:
  using Model = Rigid3d;
  static constexpr int kMinNumSamples = 3;

  P3PEstimator(const std::vector<Eigen::Vector2d>& points2d,
               const std::vector<Eigen::Vector3d>& points3d,
               const Eigen::Matrix3d& K)
      : points2d_(points2d), points3d_(points3d), K_(K) {
    const Eigen::Matrix3d K_inverse = K.inverse();
    rays_.reserve(points2d.size());
    for (const Eigen::Vector2d& uv : points2d) {
      rays_.push_back(K_inverse * uv.homogeneous());
    }
  }

  int NumData() const { return static_cast<int>(points2d_.size()); }

  // Up to four poses from a minimal sample; none for a degenerate one. Only
  // minimal samples: the least-squares refit is done outside RANSAC.
  void Estimate(const std::vector<int>& sample,
                std::vector<Model>* models) const {
    THROW_CHECK_EQ(sample.size(), static_cast<size_t>(kMinNumSamples));
    const Eigen::Vector3d& a = points3d_[sample[0]];
    const Eigen::Vector3d& b = points3d_[sample[1]];
    const Eigen::Vector3d& c = points3d_[sample[2]];
    if (!IsNonDegenerateTriangle(a, b, c)) return;
    for (const Rigid3d& pose :
         SolveP3P({rays_[sample[0]], rays_[sample[1]], rays_[sample[2]]},
                  {a, b, c})) {
      models->push_back(pose);
    }
  }

  void Residuals(const Model& cam_from_world,
                 std::vector<double>* squared_errors) const {
    squared_errors->resize(points2d_.size());
    for (size_t i = 0; i < points2d_.size(); ++i) {
      double depth = 0;
      const Eigen::Vector2d uv =
          ProjectToPixel(K_, cam_from_world, points3d_[i], &depth);
      (*squared_errors)[i] = depth > kMinDepth
                                 ? (uv - points2d_[i]).squaredNorm()
                                 : std::numeric_limits<double>::infinity();
    }
  }

 private:
  // Whether three world points span a usable triangle (not collinear or
  // coincident, relative to their extent).
  static bool IsNonDegenerateTriangle(const Eigen::Vector3d& a,
                                      const Eigen::Vector3d& b,
                                      const Eigen::Vector3d& c) {
    const Eigen::Vector3d ab = b - a;
    const Eigen::Vector3d ac = c - a;
    const double scale2 = std::max(ab.squaredNorm(), ac.squaredNorm());
    if (!(scale2 > 0)) return false;
    return ab.cross(ac).norm() > 1e-6 * scale2;
  }

  const std::vector<Eigen::Vector2d>& points2d_;
  const std::vector<Eigen::Vector3d>& points3d_;
  const Eigen::Matrix3d K_;
  std::vector<Eigen::Vector3d> rays_;  // K^-1 (u, v, 1) per correspondence.
};

// The RANSAC score (MSAC: sum over inliers of threshold^2 - e^2) and inliers
// of one pose, with the same rule RANSAC used.
struct ScoredPose {
  Rigid3d cam_from_world;
  double score = -std::numeric_limits<double>::infinity();
  int num_inliers = 0;
  std::vector<char> inlier_mask;
};

ScoredPose ScorePose(const P3PEstimator& estimator, const Rigid3d& pose,
                     const RansacOptions& options) {
  ScoredPose scored;
  scored.cam_from_world = pose;
  std::vector<double> residuals;
  estimator.Residuals(pose, &residuals);
  scored.score =
      internal::ScoreResiduals(residuals, estimator.NumData(), options,
                               &scored.inlier_mask, &scored.num_inliers);
  return scored;
}

}  // namespace

bool PnpOptions::Check() const {
  return max_reprojection_error_px > 0 && min_inliers >= 4 &&
         min_iterations >= 0 && max_iterations >= 1 &&
         min_iterations <= max_iterations && confidence > 0 &&
         confidence <= 1 && refine_iterations >= 1;
}

const char* ToString(PnpFailure reason) {
  switch (reason) {
    case PnpFailure::kNone:
      return "none";
    case PnpFailure::kTooFewCorrespondences:
      return "too_few_correspondences";
    case PnpFailure::kNoHypothesis:
      return "no_hypothesis";
    case PnpFailure::kTooFewInliers:
      return "too_few_inliers";
  }
  return "unknown";
}

PnpResult EstimatePosePnpRansac(
    const std::vector<Eigen::Vector2d>& points2d,
    const std::vector<Eigen::Vector3d>& points3d, const Eigen::Matrix3d& K,
    const PnpOptions& options,
    const std::optional<Rigid3d>& prior_cam_from_world) {
  THROW_CHECK(options.Check());
  THROW_CHECK_EQ(points2d.size(), points3d.size());
  THROW_CHECK(K(0, 0) > 0 && K(1, 1) > 0);

  const size_t n = points2d.size();
  PnpResult result;
  result.inlier_mask.assign(n, 0);
  if (n < static_cast<size_t>(std::max(4, options.min_inliers))) {
    result.reason = PnpFailure::kTooFewCorrespondences;
    return result;
  }

  // Residuals are squared pixels: sigma 1 and the squared threshold as chi2
  // bound make the score MSAC's truncated quadratic cost.
  const double max_error2 =
      options.max_reprojection_error_px * options.max_reprojection_error_px;
  RansacOptions ransac_options;
  ransac_options.min_num_iterations = options.min_iterations;
  ransac_options.max_num_iterations = options.max_iterations;
  ransac_options.confidence = options.confidence;
  ransac_options.sigma = 1.0;
  ransac_options.inlier_chi2 = max_error2;
  ransac_options.score_chi2 = max_error2;
  ransac_options.num_local_refinements = 0;
  ransac_options.random_seed = options.random_seed;

  const P3PEstimator estimator(points2d, points3d, K);
  const RansacResult<Rigid3d> ransac = Ransac(estimator, ransac_options);
  result.num_iterations = ransac.num_iterations;

  ScoredPose best;
  bool have_hypothesis = false;
  if (ransac.success) {
    best.cam_from_world = ransac.model;
    best.score = ransac.score;
    best.num_inliers = ransac.num_inliers;
    best.inlier_mask = ransac.inlier_mask;
    have_hypothesis = true;
  }
  // The prior competes with the sampled winner under the same score.
  if (prior_cam_from_world.has_value() &&
      prior_cam_from_world->rotation.coeffs().allFinite() &&
      prior_cam_from_world->translation.allFinite()) {
    ScoredPose prior =
        ScorePose(estimator, *prior_cam_from_world, ransac_options);
    if (!have_hypothesis || prior.score > best.score) {
      best = std::move(prior);
      have_hypothesis = true;
      result.prior_was_best = true;
    }
  }

  if (!have_hypothesis) {
    result.reason = PnpFailure::kNoHypothesis;
    return result;
  }
  result.best_hypothesis_inliers = best.num_inliers;
  if (best.num_inliers < options.min_inliers) {
    result.reason = PnpFailure::kTooFewInliers;
    return result;
  }

  // Refinement: motion-only least squares on the inliers with the pixel
  // threshold as Huber delta and chi2 bound (octave 0, unit information),
  // then a re-classification of all correspondences; twice, so that inliers
  // the better pose recovers take part. A refit is kept only if it scores
  // at least as well.
  if (options.refine) {
    PoseOptimizationOptions refine_options;
    refine_options.scale_factor = 1.0;
    refine_options.chi2_threshold = max_error2;
    refine_options.huber_delta = options.max_reprojection_error_px;
    refine_options.num_rounds = 2;
    refine_options.num_robust_rounds = 2;
    refine_options.iterations_per_round = options.refine_iterations;
    refine_options.min_inliers = 4;
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<PoseObservation> observations;
      observations.reserve(best.num_inliers);
      for (size_t i = 0; i < n; ++i) {
        if (best.inlier_mask[i]) {
          observations.push_back({points2d[i], points3d[i], 0});
        }
      }
      const PoseOptimizationResult refined = OptimizePoseMotionOnly(
          observations, K, best.cam_from_world, refine_options);
      if (!refined.success) break;
      ScoredPose scored =
          ScorePose(estimator, refined.cam_from_world, ransac_options);
      if (!(scored.score >= best.score)) break;
      best = std::move(scored);
    }
  }

  if (best.num_inliers < options.min_inliers) {
    result.reason = PnpFailure::kTooFewInliers;
    return result;
  }
  result.success = true;
  result.cam_from_world = best.cam_from_world;
  result.inlier_mask = best.inlier_mask;
  result.num_inliers = best.num_inliers;
  return result;
}

}  // namespace slamdb
