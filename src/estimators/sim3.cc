#include "estimators/sim3.h"

#include <ceres/ceres.h>

#include <algorithm>

#include "estimators/ransac.h"
#include "geometry/align.h"
#include "util/check.h"

namespace slamdb {
namespace {

class Sim3Estimator {
 public:
  using Model = Sim3d;
  static constexpr int kMinNumSamples = 3;

  Sim3Estimator(const std::vector<Sim3Correspondence>& data, const Eigen::Matrix3d& K)
      : data_(data), K_(K) {}

  int NumData() const { return static_cast<int>(data_.size()); }

  void Estimate(const std::vector<int>& sample, std::vector<Model>* models) const {
    std::vector<Eigen::Vector3d> src, dst;
    for (int i : sample) {
      src.push_back(data_[i].point2);
      dst.push_back(data_[i].point1);
    }
    if (const std::optional<Sim3d> s = AlignPointSets(src, dst, AlignmentType::kSim3)) {
      if (s->scale > 0 && std::isfinite(s->scale)) models->push_back(*s);
    }
  }

  // Reprojection errors in image 1 (point 2 moved by S) and image 2 (point 1
  // moved by S^-1), each divided by its pixel variance; a point behind a
  // camera gets an error no threshold passes.
  void Residuals(const Model& model, std::vector<double>* squared_errors) const {
    const Sim3d inverse = model.Inverse();
    squared_errors->resize(2 * data_.size());
    for (size_t i = 0; i < data_.size(); ++i) {
      const Sim3Correspondence& c = data_[i];
      (*squared_errors)[2 * i] = Error(model * c.point2, c.pixel1) / c.sigma2_1;
      (*squared_errors)[2 * i + 1] = Error(inverse * c.point1, c.pixel2) / c.sigma2_2;
    }
  }

 private:
  double Error(const Eigen::Vector3d& x, const Eigen::Vector2d& pixel) const {
    if (x.z() <= 0) return std::numeric_limits<double>::max();
    const Eigen::Vector3d p = K_ * x;
    return (p.head<2>() / p.z() - pixel).squaredNorm();
  }

  const std::vector<Sim3Correspondence>& data_;
  const Eigen::Matrix3d K_;
};

// Reprojection of point2 into image 1 through S, and of point1 into image 2
// through S^-1, divided by the pixel sigma. Parameters: qw qx qy qz, t, log s.
struct Sim3ReprojectionCost {
  Sim3ReprojectionCost(const Sim3Correspondence& c, const Eigen::Matrix3d& K)
      : c(c), fx(K(0, 0)), fy(K(1, 1)), cx(K(0, 2)), cy(K(1, 2)) {}

  template <typename T>
  bool operator()(const T* p, T* residual) const {
    const Eigen::Quaternion<T> q(p[0], p[1], p[2], p[3]);
    const Eigen::Matrix<T, 3, 1> t(p[4], p[5], p[6]);
    const T s = ceres::exp(p[7]);
    const Eigen::Matrix<T, 3, 1> x1 = s * (q * c.point2.cast<T>()) + t;
    const Eigen::Matrix<T, 3, 1> x2 = (q.conjugate() * (c.point1.cast<T>() - t)) / s;
    const T w1 = T(1 / std::sqrt(c.sigma2_1)), w2 = T(1 / std::sqrt(c.sigma2_2));
    residual[0] = w1 * (T(fx) * x1.x() / x1.z() + T(cx) - T(c.pixel1.x()));
    residual[1] = w1 * (T(fy) * x1.y() / x1.z() + T(cy) - T(c.pixel1.y()));
    residual[2] = w2 * (T(fx) * x2.x() / x2.z() + T(cx) - T(c.pixel2.x()));
    residual[3] = w2 * (T(fy) * x2.y() / x2.z() + T(cy) - T(c.pixel2.y()));
    return true;
  }

  Sim3Correspondence c;
  double fx, fy, cx, cy;
};

// A least-squares problem over one Sim(3), parameterized as qw qx qy qz, t,
// log s (a quaternion manifold, the rest Euclidean), with a Huber loss at
// sqrt(huber_chi2) on every residual block; solved by dense QR.
class Sim3Problem {
 public:
  Sim3Problem(const Sim3d& initial, double huber_chi2)
      : initial_(initial),
        p_{initial.rotation.w(),    initial.rotation.x(),    initial.rotation.y(),
           initial.rotation.z(),    initial.translation.x(), initial.translation.y(),
           initial.translation.z(), std::log(initial.scale)},
        problem_(ProblemOptions()),
        huber_(std::sqrt(huber_chi2)) {}

  template <typename Cost, int kResiduals>
  void Add(Cost* cost) {
    problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<Cost, kResiduals, 8>(cost), &huber_,
                              p_);
  }

  // The solution, or the initial Sim(3) when Ceres gives none usable.
  Sim3d Solve(int iterations, bool fix_scale) {
    ceres::ProductManifold<ceres::QuaternionManifold, ceres::EuclideanManifold<4>> free{
        ceres::QuaternionManifold(), ceres::EuclideanManifold<4>()};
    ceres::ProductManifold<ceres::QuaternionManifold, ceres::SubsetManifold> fixed_scale{
        ceres::QuaternionManifold(), ceres::SubsetManifold(4, {3})};
    if (fix_scale) {
      problem_.SetManifold(p_, &fixed_scale);
    } else {
      problem_.SetManifold(p_, &free);
    }
    ceres::Solver::Options options;
    options.max_num_iterations = iterations;
    options.linear_solver_type = ceres::DENSE_QR;
    options.num_threads = 1;
    options.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem_, &summary);
    if (!summary.IsSolutionUsable()) return initial_;
    Sim3d refined;
    refined.rotation = Eigen::Quaterniond(p_[0], p_[1], p_[2], p_[3]).normalized();
    refined.translation = Eigen::Vector3d(p_[4], p_[5], p_[6]);
    refined.scale = std::exp(p_[7]);
    return refined;
  }

 private:
  static ceres::Problem::Options ProblemOptions() {
    ceres::Problem::Options o;
    o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    return o;
  }

  const Sim3d initial_;
  double p_[8];
  ceres::Problem problem_;
  ceres::HuberLoss huber_;
};

// Refines `s` on the correspondences flagged in `mask`.
Sim3d RefineByReprojection(const std::vector<Sim3Correspondence>& data,
                           const std::vector<char>& mask, const Eigen::Matrix3d& K,
                           double inlier_chi2, int iterations, const Sim3d& s) {
  Sim3Problem problem(s, inlier_chi2);
  for (size_t i = 0; i < data.size(); ++i) {
    if (mask[i]) problem.Add<Sim3ReprojectionCost, 4>(new Sim3ReprojectionCost(data[i], K));
  }
  return problem.Solve(iterations, /*fix_scale=*/false);
}

// Reprojection of a fixed world point through S and a fixed rigid view
// transform, divided by the pixel sigma. Parameters as Sim3ReprojectionCost.
struct Sim3ViewCost {
  Sim3ViewCost(const Sim3ViewObservation& o, const Rigid3d& view_from_view0,
               const Eigen::Matrix3d& K)
      : o(o), view(view_from_view0), fx(K(0, 0)), fy(K(1, 1)), cx(K(0, 2)), cy(K(1, 2)) {}

  template <typename T>
  bool operator()(const T* p, T* residual) const {
    const Eigen::Quaternion<T> q(p[0], p[1], p[2], p[3]);
    const Eigen::Matrix<T, 3, 1> t(p[4], p[5], p[6]);
    const T s = ceres::exp(p[7]);
    const Eigen::Matrix<T, 3, 1> x0 = s * (q * o.point.cast<T>()) + t;
    const Eigen::Matrix<T, 3, 1> x =
        view.rotation.cast<T>() * x0 + view.translation.cast<T>();
    const T w = T(1 / std::sqrt(o.sigma2));
    residual[0] = w * (T(fx) * x.x() / x.z() + T(cx) - T(o.pixel.x()));
    residual[1] = w * (T(fy) * x.y() / x.z() + T(cy) - T(o.pixel.y()));
    return true;
  }

  Sim3ViewObservation o;
  Rigid3d view;
  double fx, fy, cx, cy;
};

}  // namespace

Sim3d RefineSim3InViews(const std::vector<Sim3ViewObservation>& observations,
                        const std::vector<Rigid3d>& view_from_view0, const Eigen::Matrix3d& K,
                        double huber_chi2, int iterations, const Sim3d& initial) {
  if (observations.empty() || iterations <= 0) return initial;
  Sim3Problem problem(initial, huber_chi2);
  bool other_views = false;
  for (const Sim3ViewObservation& o : observations) {
    THROW_CHECK(o.view >= 0 && o.view < static_cast<int>(view_from_view0.size()));
    other_views |= o.view != 0;
    problem.Add<Sim3ViewCost, 2>(new Sim3ViewCost(o, view_from_view0[o.view], K));
  }
  return problem.Solve(iterations, /*fix_scale=*/!other_views);
}

bool Sim3Options::Check() const {
  return inlier_chi2 > 0 && min_inliers >= 3 && max_iterations >= 1 &&
         confidence > 0 && confidence <= 1 && refinement_rounds >= 0;
}

Sim3Result EstimateSim3(const std::vector<Sim3Correspondence>& correspondences,
                        const Eigen::Matrix3d& K, const Sim3Options& options) {
  THROW_CHECK(options.Check());
  Sim3Result result;
  if (static_cast<int>(correspondences.size()) < std::max(3, options.min_inliers)) {
    return result;
  }
  const Sim3Estimator estimator(correspondences, K);
  RansacOptions ransac;
  ransac.max_num_iterations = options.max_iterations;
  ransac.confidence = options.confidence;
  ransac.inlier_chi2 = options.inlier_chi2;
  ransac.score_chi2 = options.inlier_chi2;
  ransac.num_local_refinements = options.refinement_rounds;
  ransac.random_seed = options.random_seed;
  const RansacResult<Sim3d> best = Ransac(estimator, ransac);
  if (!best.success || best.num_inliers < options.min_inliers) return result;
  Sim3d model = best.model;
  std::vector<char> mask = best.inlier_mask;
  if (options.reprojection_iterations > 0) {
    model = RefineByReprojection(correspondences, mask, K, options.inlier_chi2,
                                 options.reprojection_iterations, model);
    // Re-classify: an inlier passes the threshold in both images.
    std::vector<double> errors;
    estimator.Residuals(model, &errors);
    for (size_t i = 0; i < correspondences.size(); ++i) {
      mask[i] = errors[2 * i] <= options.inlier_chi2 && errors[2 * i + 1] <= options.inlier_chi2;
    }
  }
  const int inliers = static_cast<int>(std::count(mask.begin(), mask.end(), 1));
  if (inliers < options.min_inliers) return result;
  result.success = true;
  result.cam1_from_cam2 = model;
  result.num_inliers = inliers;
  result.inlier_mask = mask;
  return result;
}

}  // namespace slamdb
