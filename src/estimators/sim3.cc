#include "estimators/sim3.h"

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

}  // namespace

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
  result.success = true;
  result.cam1_from_cam2 = best.model;
  result.num_inliers = best.num_inliers;
  result.inlier_mask = best.inlier_mask;
  return result;
}

}  // namespace slamdb
