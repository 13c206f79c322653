#include "estimators/two_view.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SVD>

#include "estimators/ransac.h"
#include "geometry/triangulation.h"
#include "util/check.h"

namespace slamdb {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Hartley's isotropic normalization: centroid at the origin, mean distance
// sqrt(2). Returns T with normalized = T * [p; 1].
Eigen::Matrix3d NormalizePoints(const std::vector<Eigen::Vector2d>& points,
                                std::vector<Eigen::Vector2d>* normalized) {
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& p : points) centroid += p;
  if (!points.empty()) centroid /= static_cast<double>(points.size());
  double mean_distance = 0.0;
  for (const Eigen::Vector2d& p : points) mean_distance += (p - centroid).norm();
  if (!points.empty()) mean_distance /= static_cast<double>(points.size());
  const double scale = mean_distance > 1e-12 ? std::sqrt(2.0) / mean_distance
                                             : 1.0;
  normalized->resize(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    (*normalized)[i] = scale * (points[i] - centroid);
  }
  Eigen::Matrix3d T;
  T << scale, 0, -scale * centroid.x(),
       0, scale, -scale * centroid.y(),
       0, 0, 1;
  return T;
}

// Null vector of A (rows padded to 9 so that the full V is the 9x9 basis).
// nullopt when the null space has more than one dimension (the data do not
// determine the model: collinear points for H, a plane or no translation for
// F), judged by the second-smallest singular value.
std::optional<Eigen::Matrix<double, 9, 1>> NullVector9(
    const Eigen::Matrix<double, Eigen::Dynamic, 9>& A) {
  const Eigen::JacobiSVD<Eigen::Matrix<double, Eigen::Dynamic, 9>> svd(
      A, Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  if (!(sv(7) > 1e-10 * sv(0))) return std::nullopt;
  return Eigen::Matrix<double, 9, 1>(svd.matrixV().col(8));
}

Eigen::Matrix3d RowMajor3x3(const Eigen::Matrix<double, 9, 1>& v) {
  Eigen::Matrix3d M;
  M << v(0), v(1), v(2), v(3), v(4), v(5), v(6), v(7), v(8);
  return M;
}

// DLT homography between normalized points at `indices`; x2 ~ H x1.
std::optional<Eigen::Matrix3d> SolveHomographyNormalized(
    const std::vector<Eigen::Vector2d>& p1, const std::vector<Eigen::Vector2d>& p2,
    const std::vector<int>& indices) {
  const int m = static_cast<int>(indices.size());
  if (m < 4) return std::nullopt;
  Eigen::Matrix<double, Eigen::Dynamic, 9> A =
      Eigen::Matrix<double, Eigen::Dynamic, 9>::Zero(std::max(2 * m, 9), 9);
  for (int j = 0; j < m; ++j) {
    const double x = p1[indices[j]].x(), y = p1[indices[j]].y();
    const double u = p2[indices[j]].x(), v = p2[indices[j]].y();
    A.row(2 * j) << 0, 0, 0, -x, -y, -1, v * x, v * y, v;
    A.row(2 * j + 1) << x, y, 1, 0, 0, 0, -u * x, -u * y, -u;
  }
  const std::optional<Eigen::Matrix<double, 9, 1>> h = NullVector9(A);
  if (!h) return std::nullopt;
  Eigen::Matrix3d H = RowMajor3x3(*h);
  H /= H.norm();
  // A homography from 3 collinear points of 4 is (nearly) singular.
  if (!H.allFinite() || std::abs(H.determinant()) < 1e-8) return std::nullopt;
  return H;
}

// Sampson reweightings of an over-determined 8-point fit.
constexpr int kNumSampsonReweightings = 3;

Eigen::Matrix3d EnforceRank2(const Eigen::Matrix3d& F) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(
      F, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d s = svd.singularValues();
  s(2) = 0.0;
  return svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();
}

// Normalized 8-point fundamental matrix at `indices`; x2^T F x1 = 0. Beyond
// 8 points the algebraic fit is iteratively reweighted by the epipolar
// gradient (Sampson distance, Torr & Murray), which is markedly more
// accurate than the plain linear fit at small baselines.
std::optional<Eigen::Matrix3d> SolveFundamentalNormalized(
    const std::vector<Eigen::Vector2d>& p1, const std::vector<Eigen::Vector2d>& p2,
    const std::vector<int>& indices) {
  const int m = static_cast<int>(indices.size());
  if (m < 8) return std::nullopt;
  std::vector<double> weights(m, 1.0);
  Eigen::Matrix<double, Eigen::Dynamic, 9> A =
      Eigen::Matrix<double, Eigen::Dynamic, 9>::Zero(std::max(m, 9), 9);
  std::optional<Eigen::Matrix3d> F;
  const int num_passes = m > 8 ? 1 + kNumSampsonReweightings : 1;
  for (int pass = 0; pass < num_passes; ++pass) {
    for (int j = 0; j < m; ++j) {
      const double x = p1[indices[j]].x(), y = p1[indices[j]].y();
      const double u = p2[indices[j]].x(), v = p2[indices[j]].y();
      A.row(j) << u * x, u * y, u, v * x, v * y, v, x, y, 1;
      A.row(j) *= weights[j];
    }
    const std::optional<Eigen::Matrix<double, 9, 1>> f = NullVector9(A);
    if (!f) break;  // Keeps the previous pass's estimate, if any.
    Eigen::Matrix3d F_pass = EnforceRank2(RowMajor3x3(*f));
    const double norm = F_pass.norm();
    if (!F_pass.allFinite() || norm == 0.0) break;
    F = F_pass / norm;
    if (pass + 1 == num_passes) break;
    for (int j = 0; j < m; ++j) {
      const Eigen::Vector3d x1 = p1[indices[j]].homogeneous();
      const Eigen::Vector3d x2 = p2[indices[j]].homogeneous();
      const Eigen::Vector3d line2 = *F * x1;
      const Eigen::Vector3d line1 = F->transpose() * x2;
      const double gradient2 =
          line2.head<2>().squaredNorm() + line1.head<2>().squaredNorm();
      weights[j] = gradient2 > 1e-12 ? 1.0 / std::sqrt(gradient2) : 1.0;
    }
  }
  return F;
}

// Pixel points of the matches and their normalization, shared by H and F.
class NormalizedMatches {
 public:
  explicit NormalizedMatches(const std::vector<PixelMatch>& matches) {
    points1_.reserve(matches.size());
    points2_.reserve(matches.size());
    for (const PixelMatch& m : matches) {
      points1_.push_back(m.first);
      points2_.push_back(m.second);
    }
    T1_ = NormalizePoints(points1_, &normalized1_);
    T2_ = NormalizePoints(points2_, &normalized2_);
  }

  int NumData() const { return static_cast<int>(points1_.size()); }

 protected:
  std::vector<Eigen::Vector2d> points1_, points2_;
  std::vector<Eigen::Vector2d> normalized1_, normalized2_;
  Eigen::Matrix3d T1_, T2_;
};

// RANSAC estimator (see ransac.h) of the homography cur ~ H ref in pixels.
// Residuals: squared transfer errors in the current and the reference image.
class HomographyEstimator : public NormalizedMatches {
 public:
  using Model = Eigen::Matrix3d;
  static constexpr int kMinNumSamples = 4;

  using NormalizedMatches::NormalizedMatches;

  void Estimate(const std::vector<int>& sample, std::vector<Model>* models) const {
    const std::optional<Eigen::Matrix3d> Hn =
        SolveHomographyNormalized(normalized1_, normalized2_, sample);
    if (!Hn) return;
    Eigen::Matrix3d H = T2_.inverse() * *Hn * T1_;
    H /= H.norm();
    if (H.allFinite()) models->push_back(H);
  }

  void Residuals(const Model& H21, std::vector<double>* squared_errors) const {
    const int n = NumData();
    squared_errors->assign(2 * n, kInf);
    Eigen::Matrix3d H12;
    bool invertible = false;
    double det = 0.0;
    H21.computeInverseAndDetWithCheck(H12, det, invertible, 1e-14);
    if (!invertible) return;
    for (int i = 0; i < n; ++i) {
      (*squared_errors)[2 * i] = TransferError(H21, points1_[i], points2_[i]);
      (*squared_errors)[2 * i + 1] = TransferError(H12, points2_[i], points1_[i]);
    }
  }

 private:
  // |to - H from|^2 in pixels; infinity when H maps `from` to infinity.
  static double TransferError(const Eigen::Matrix3d& H,
                              const Eigen::Vector2d& from,
                              const Eigen::Vector2d& to) {
    const Eigen::Vector3d x = H * from.homogeneous();
    if (std::abs(x.z()) < 1e-12) return kInf;
    return (x.hnormalized() - to).squaredNorm();
  }
};

// RANSAC estimator of the fundamental matrix cur^T F ref = 0 in pixels.
// Residuals: squared distances to the epipolar lines in the current and the
// reference image.
class FundamentalEstimator : public NormalizedMatches {
 public:
  using Model = Eigen::Matrix3d;
  static constexpr int kMinNumSamples = 8;

  using NormalizedMatches::NormalizedMatches;

  void Estimate(const std::vector<int>& sample, std::vector<Model>* models) const {
    const std::optional<Eigen::Matrix3d> Fn =
        SolveFundamentalNormalized(normalized1_, normalized2_, sample);
    if (!Fn) return;
    Eigen::Matrix3d F = T2_.transpose() * *Fn * T1_;
    F /= F.norm();
    if (F.allFinite()) models->push_back(F);
  }

  void Residuals(const Model& F21, std::vector<double>* squared_errors) const {
    const int n = NumData();
    squared_errors->resize(2 * n);
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d x1 = points1_[i].homogeneous();
      const Eigen::Vector3d x2 = points2_[i].homogeneous();
      const Eigen::Vector3d line2 = F21 * x1;
      const Eigen::Vector3d line1 = F21.transpose() * x2;
      (*squared_errors)[2 * i] = LineError(line2, x2);
      (*squared_errors)[2 * i + 1] = LineError(line1, x1);
    }
  }

 private:
  static double LineError(const Eigen::Vector3d& line, const Eigen::Vector3d& x) {
    const double normal2 = line.head<2>().squaredNorm();
    if (normal2 < 1e-300) return kInf;
    const double d = line.dot(x);
    return d * d / normal2;
  }
};

// The 8 Faugeras hypotheses; `singular_values` receives those of K^-1 H K.
std::vector<Rigid3d> DecomposeHomographyImpl(const Eigen::Matrix3d& H,
                                             const Eigen::Matrix3d& K,
                                             Eigen::Vector3d* singular_values) {
  const Eigen::Matrix3d A = K.inverse() * H * K;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(
      A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d& U = svd.matrixU();
  const Eigen::Matrix3d& V = svd.matrixV();
  const Eigen::Vector3d& w = svd.singularValues();
  *singular_values = w;
  const double s = U.determinant() * V.determinant();
  const double d1 = w(0), d2 = w(1), d3 = w(2);
  std::vector<Rigid3d> hypotheses;
  if (!(d3 > 0.0) || d1 / d2 < 1.00001 || d2 / d3 < 1.00001) return hypotheses;

  const double d1s = d1 * d1, d2s = d2 * d2, d3s = d3 * d3;
  const double aux1 = std::sqrt((d1s - d2s) / (d1s - d3s));
  const double aux3 = std::sqrt((d2s - d3s) / (d1s - d3s));
  const double x1[4] = {aux1, aux1, -aux1, -aux1};
  const double x3[4] = {aux3, -aux3, aux3, -aux3};

  auto add = [&](const Eigen::Matrix3d& Rp, const Eigen::Vector3d& tp) {
    const Eigen::Matrix3d R = s * U * Rp * V.transpose();
    const Eigen::Vector3d t = U * tp;
    hypotheses.emplace_back(Eigen::Quaterniond(R), t.normalized());
  };

  // Case d' = d2: R' is a rotation about the second axis.
  const double sin_theta_abs =
      std::sqrt((d1s - d2s) * (d2s - d3s)) / ((d1 + d3) * d2);
  const double cos_theta = (d2s + d1 * d3) / ((d1 + d3) * d2);
  const double sin_theta[4] = {sin_theta_abs, -sin_theta_abs, -sin_theta_abs,
                               sin_theta_abs};
  for (int i = 0; i < 4; ++i) {
    Eigen::Matrix3d Rp;
    Rp << cos_theta, 0, -sin_theta[i],
          0, 1, 0,
          sin_theta[i], 0, cos_theta;
    add(Rp, (d1 - d3) * Eigen::Vector3d(x1[i], 0, -x3[i]));
  }

  // Case d' = -d2: R' is a reflection-composed rotation.
  const double sin_phi_abs =
      std::sqrt((d1s - d2s) * (d2s - d3s)) / ((d1 - d3) * d2);
  const double cos_phi = (d1 * d3 - d2s) / ((d1 - d3) * d2);
  const double sin_phi[4] = {sin_phi_abs, -sin_phi_abs, -sin_phi_abs,
                             sin_phi_abs};
  for (int i = 0; i < 4; ++i) {
    Eigen::Matrix3d Rp;
    Rp << cos_phi, 0, sin_phi[i],
          0, -1, 0,
          sin_phi[i], 0, -cos_phi;
    add(Rp, (d1 + d3) * Eigen::Vector3d(x1[i], 0, x3[i]));
  }
  return hypotheses;
}

// What one motion hypothesis makes of the model inliers.
struct HypothesisEvaluation {
  int num_consistent = 0;
  int num_triangulated = 0;
  // Parallax reached by min_num_triangulated consistent points (the k-th
  // largest parallax, or the smallest when there are fewer).
  double parallax_deg = 0.0;
  std::vector<char> triangulated;
  std::vector<Eigen::Vector3d> points3d;
  std::vector<double> depths;
  std::vector<double> parallaxes;  // Of the triangulated points.
};

HypothesisEvaluation EvaluateHypothesis(
    const Rigid3d& cur_from_ref, const std::vector<Eigen::Vector2d>& normalized1,
    const std::vector<Eigen::Vector2d>& normalized2,
    const std::vector<char>& inlier_mask, const Eigen::Vector2d& focal_length,
    const TwoViewOptions& options) {
  const size_t n = normalized1.size();
  HypothesisEvaluation eval;
  eval.triangulated.assign(n, 0);
  eval.points3d.assign(n, Eigen::Vector3d::Zero());
  const Rigid3d ref_from_ref;
  const Eigen::Vector3d center1 = Eigen::Vector3d::Zero();
  const Eigen::Vector3d center2 = cur_from_ref.Inverse().translation;
  const double max_sq_error =
      options.reproj_chi2 * options.sigma_px * options.sigma_px;
  std::vector<double> consistent_parallaxes;
  for (size_t i = 0; i < n; ++i) {
    if (!inlier_mask[i]) continue;
    const std::optional<Eigen::Vector3d> point = TriangulatePoint(
        ref_from_ref, cur_from_ref, normalized1[i], normalized2[i]);
    if (!point) continue;
    const double parallax = ParallaxAngleDeg(center1, center2, *point);
    const bool low_parallax = parallax < options.min_point_parallax_deg;
    const double depth1 = point->z();
    const double depth2 = DepthInCamera(cur_from_ref, *point);
    // The depth sign of a point seen with almost parallel rays is noise.
    if (!low_parallax && (depth1 <= 0.0 || depth2 <= 0.0)) continue;
    if (SquaredReprojectionErrorPx(ref_from_ref, *point, normalized1[i],
                                   focal_length) > max_sq_error ||
        SquaredReprojectionErrorPx(cur_from_ref, *point, normalized2[i],
                                   focal_length) > max_sq_error) {
      continue;
    }
    ++eval.num_consistent;
    consistent_parallaxes.push_back(parallax);
    if (!low_parallax) {
      ++eval.num_triangulated;
      eval.triangulated[i] = 1;
      eval.points3d[i] = *point;
      eval.depths.push_back(depth1);
      eval.parallaxes.push_back(parallax);
    }
  }
  if (!consistent_parallaxes.empty()) {
    const size_t k = std::min<size_t>(
        static_cast<size_t>(options.min_num_triangulated),
        consistent_parallaxes.size()) - 1;
    std::nth_element(consistent_parallaxes.begin(),
                     consistent_parallaxes.begin() + k,
                     consistent_parallaxes.end(), std::greater<double>());
    eval.parallax_deg = consistent_parallaxes[k];
  }
  return eval;
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  double median = values[mid];
  if (values.size() % 2 == 0) {
    median = 0.5 * (median + *std::max_element(values.begin(),
                                               values.begin() + mid));
  }
  return median;
}

}  // namespace

bool TwoViewOptions::Check() const {
  return min_num_matches >= 8 && ransac_iterations > 0 &&
         num_local_refinements >= 0 && sigma_px > 0.0 &&
         homography_chi2 > 0.0 && fundamental_chi2 > 0.0 &&
         score_chi2 >= homography_chi2 && score_chi2 >= fundamental_chi2 &&
         min_homography_ratio >= 0.0 && min_homography_ratio <= 1.0 &&
         reproj_chi2 > 0.0 && min_point_parallax_deg >= 0.0 &&
         min_parallax_deg >= 0.0 && min_parallax_deg < 180.0 &&
         min_num_triangulated > 0 && min_consistent_ratio >= 0.0 &&
         min_consistent_ratio <= 1.0 && max_second_best_ratio > 0.0 &&
         max_second_best_ratio <= 1.0;
}

std::string TwoViewFailureName(TwoViewFailure failure) {
  switch (failure) {
    case TwoViewFailure::kNone: return "none";
    case TwoViewFailure::kTooFewMatches: return "too_few_matches";
    case TwoViewFailure::kNoParallax: return "no_parallax";
    case TwoViewFailure::kAmbiguous: return "ambiguous";
    case TwoViewFailure::kTooFewPoints: return "too_few_points";
  }
  return "unknown";
}

std::string TwoViewModelName(TwoViewModel model) {
  switch (model) {
    case TwoViewModel::kNone: return "none";
    case TwoViewModel::kHomography: return "homography";
    case TwoViewModel::kFundamental: return "fundamental";
  }
  return "unknown";
}

std::optional<Eigen::Matrix3d> EstimateHomography(
    const std::vector<Eigen::Vector2d>& points1,
    const std::vector<Eigen::Vector2d>& points2) {
  THROW_CHECK_EQ(points1.size(), points2.size());
  std::vector<Eigen::Vector2d> n1, n2;
  const Eigen::Matrix3d T1 = NormalizePoints(points1, &n1);
  const Eigen::Matrix3d T2 = NormalizePoints(points2, &n2);
  std::vector<int> all(points1.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  const std::optional<Eigen::Matrix3d> Hn = SolveHomographyNormalized(n1, n2, all);
  if (!Hn) return std::nullopt;
  const Eigen::Matrix3d H = T2.inverse() * *Hn * T1;
  if (!H.allFinite()) return std::nullopt;
  return H / H.norm();
}

std::optional<Eigen::Matrix3d> EstimateFundamental(
    const std::vector<Eigen::Vector2d>& points1,
    const std::vector<Eigen::Vector2d>& points2) {
  THROW_CHECK_EQ(points1.size(), points2.size());
  std::vector<Eigen::Vector2d> n1, n2;
  const Eigen::Matrix3d T1 = NormalizePoints(points1, &n1);
  const Eigen::Matrix3d T2 = NormalizePoints(points2, &n2);
  std::vector<int> all(points1.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  const std::optional<Eigen::Matrix3d> Fn = SolveFundamentalNormalized(n1, n2, all);
  if (!Fn) return std::nullopt;
  const Eigen::Matrix3d F = T2.transpose() * *Fn * T1;
  if (!F.allFinite()) return std::nullopt;
  return F / F.norm();
}

std::array<Rigid3d, 4> DecomposeEssential(const Eigen::Matrix3d& E) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(
      E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d& U = svd.matrixU();
  const Eigen::Matrix3d& V = svd.matrixV();
  const Eigen::Vector3d t = U.col(2).normalized();
  Eigen::Matrix3d W;
  W << 0, -1, 0,
       1, 0, 0,
       0, 0, 1;
  Eigen::Matrix3d R1 = U * W * V.transpose();
  if (R1.determinant() < 0) R1 = -R1;
  Eigen::Matrix3d R2 = U * W.transpose() * V.transpose();
  if (R2.determinant() < 0) R2 = -R2;
  const Eigen::Quaterniond q1(R1), q2(R2);
  return {Rigid3d(q1, t), Rigid3d(q2, t), Rigid3d(q1, -t), Rigid3d(q2, -t)};
}

std::vector<Rigid3d> DecomposeHomography(const Eigen::Matrix3d& H,
                                         const Eigen::Matrix3d& K) {
  Eigen::Vector3d singular_values;
  return DecomposeHomographyImpl(H, K, &singular_values);
}

TwoViewResult InitializeTwoView(const std::vector<PixelMatch>& matches,
                                const Eigen::Matrix3d& K,
                                const TwoViewOptions& options) {
  THROW_CHECK(options.Check());
  THROW_CHECK_MSG(K(0, 0) > 0 && K(1, 1) > 0 && K(0, 1) == 0 && K(1, 0) == 0 &&
                      K(2, 0) == 0 && K(2, 1) == 0 && K(2, 2) == 1,
                  "K must be a pinhole matrix [fx 0 cx; 0 fy cy; 0 0 1]");
  const size_t n = matches.size();
  TwoViewResult result;
  result.inlier_mask.assign(n, 0);
  result.triangulated.assign(n, 0);
  result.points3d.assign(n, Eigen::Vector3d::Zero());
  if (n < static_cast<size_t>(std::max(8, options.min_num_matches))) {
    result.failure = TwoViewFailure::kTooFewMatches;
    return result;
  }

  // 1. Both models on the same sample budget.
  RansacOptions ransac;
  ransac.min_num_iterations = options.ransac_iterations;
  ransac.max_num_iterations = options.ransac_iterations;
  ransac.confidence = 1.0;
  ransac.sigma = options.sigma_px;
  ransac.score_chi2 = options.score_chi2;
  ransac.num_local_refinements = options.num_local_refinements;
  ransac.random_seed = options.random_seed;

  RansacOptions ransac_h = ransac;
  ransac_h.inlier_chi2 = options.homography_chi2;
  const RansacResult<Eigen::Matrix3d> h =
      Ransac(HomographyEstimator(matches), ransac_h);
  RansacOptions ransac_f = ransac;
  ransac_f.inlier_chi2 = options.fundamental_chi2;
  const RansacResult<Eigen::Matrix3d> f =
      Ransac(FundamentalEstimator(matches), ransac_f);

  result.homography_score = h.success ? h.score : 0.0;
  result.fundamental_score = f.success ? f.score : 0.0;
  result.num_homography_inliers = h.success ? h.num_inliers : 0;
  result.num_fundamental_inliers = f.success ? f.num_inliers : 0;
  if (h.success) result.homography = h.model;
  if (f.success) result.fundamental = f.model;
  const double score_sum = result.homography_score + result.fundamental_score;
  if (!(score_sum > 0.0)) {
    result.failure = TwoViewFailure::kTooFewPoints;
    return result;
  }

  // 2. Model selection.
  result.homography_ratio = result.homography_score / score_sum;
  const bool use_homography =
      result.homography_ratio > options.min_homography_ratio;
  const RansacResult<Eigen::Matrix3d>& chosen = use_homography ? h : f;
  result.model =
      use_homography ? TwoViewModel::kHomography : TwoViewModel::kFundamental;
  result.inlier_mask = chosen.inlier_mask;
  result.num_inliers = chosen.num_inliers;
  if (result.num_inliers < options.min_num_triangulated) {
    result.failure = TwoViewFailure::kTooFewPoints;
    return result;
  }

  // 3. Motion hypotheses.
  std::vector<Rigid3d> hypotheses;
  if (use_homography) {
    Eigen::Vector3d singular_values;
    hypotheses = DecomposeHomographyImpl(chosen.model, K, &singular_values);
    if (hypotheses.empty()) {
      // All singular values equal: H is a rotation (no translation). Two
      // equal: translation along the plane normal, not decomposed here.
      const bool rotation_only =
          !(singular_values(2) > 0.0) ||
          singular_values(0) / singular_values(2) < 1.00001;
      result.failure = rotation_only ? TwoViewFailure::kNoParallax
                                     : TwoViewFailure::kAmbiguous;
      return result;
    }
  } else {
    const Eigen::Matrix3d E = K.transpose() * chosen.model * K;
    const std::array<Rigid3d, 4> four = DecomposeEssential(E);
    hypotheses.assign(four.begin(), four.end());
  }

  const Eigen::Matrix3d K_inv = K.inverse();
  std::vector<Eigen::Vector2d> normalized1(n), normalized2(n);
  for (size_t i = 0; i < n; ++i) {
    normalized1[i] = (K_inv * matches[i].first.homogeneous()).hnormalized();
    normalized2[i] = (K_inv * matches[i].second.homogeneous()).hnormalized();
  }
  const Eigen::Vector2d focal_length(K(0, 0), K(1, 1));

  int best = -1;
  int second_best_count = 0;
  std::vector<HypothesisEvaluation> evals;
  evals.reserve(hypotheses.size());
  for (const Rigid3d& hypothesis : hypotheses) {
    evals.push_back(EvaluateHypothesis(hypothesis, normalized1, normalized2,
                                       result.inlier_mask, focal_length,
                                       options));
    const int count = evals.back().num_consistent;
    const int index = static_cast<int>(evals.size()) - 1;
    if (best < 0 || count > evals[best].num_consistent) {
      if (best >= 0) second_best_count = evals[best].num_consistent;
      best = index;
    } else {
      second_best_count = std::max(second_best_count, count);
    }
  }
  const HypothesisEvaluation& winner = evals[best];
  result.best_num_consistent = winner.num_consistent;
  result.second_best_num_consistent = second_best_count;
  result.parallax_deg = winner.parallax_deg;

  // 4. Acceptance (ORB-SLAM's rules, checked in an order that names the
  // cause: with no parallax, every hypothesis with the right rotation
  // explains the points alike).
  const double min_consistent = std::max<double>(
      options.min_num_triangulated,
      options.min_consistent_ratio * result.num_inliers);
  if (winner.num_consistent < min_consistent) {
    result.failure = TwoViewFailure::kTooFewPoints;
    return result;
  }
  if (winner.parallax_deg < options.min_parallax_deg) {
    result.failure = TwoViewFailure::kNoParallax;
    return result;
  }
  if (second_best_count >=
      options.max_second_best_ratio * winner.num_consistent) {
    result.failure = TwoViewFailure::kAmbiguous;
    return result;
  }
  if (winner.num_triangulated < options.min_num_triangulated) {
    result.failure = TwoViewFailure::kTooFewPoints;
    return result;
  }

  result.success = true;
  result.failure = TwoViewFailure::kNone;
  result.cam_from_world = hypotheses[best];
  result.triangulated = winner.triangulated;
  result.points3d = winner.points3d;
  result.num_triangulated = winner.num_triangulated;
  result.median_depth = Median(winner.depths);
  result.median_parallax_deg = Median(winner.parallaxes);
  return result;
}

}  // namespace slamdb
