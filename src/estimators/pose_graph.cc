#include "estimators/pose_graph.h"

#include <ceres/ceres.h>

#include <array>
#include <cmath>

#include "estimators/ceres_solver.h"
#include "util/check.h"

namespace slamdb {
namespace {

// Parameters of one pose: qw qx qy qz, tx ty tz, log scale.
using PoseBlock = std::array<double, 8>;

PoseBlock ToBlock(const Sim3d& s) {
  return {s.rotation.w(), s.rotation.x(), s.rotation.y(), s.rotation.z(),
          s.translation.x(), s.translation.y(), s.translation.z(), std::log(s.scale)};
}

Sim3d FromBlock(const PoseBlock& b) {
  Sim3d s;
  s.rotation = Eigen::Quaterniond(b[0], b[1], b[2], b[3]).normalized();
  s.translation = Eigen::Vector3d(b[4], b[5], b[6]);
  s.scale = std::exp(b[7]);
  return s;
}

// E = M^-1 * S_i * S_j^-1 should be the identity.
struct Sim3EdgeCost {
  Sim3EdgeCost(const Sim3d& measured, double weight)
      : inv_q(measured.rotation.conjugate()),
        t(measured.translation),
        log_s(std::log(measured.scale)),
        weight(weight) {}

  template <typename T>
  bool operator()(const T* pi, const T* pj, T* residual) const {
    using Quat = Eigen::Quaternion<T>;
    using Vec3 = Eigen::Matrix<T, 3, 1>;
    const Quat qi(pi[0], pi[1], pi[2], pi[3]), qj(pj[0], pj[1], pj[2], pj[3]);
    const Vec3 ti(pi[4], pi[5], pi[6]), tj(pj[4], pj[5], pj[6]);
    // A = S_i * S_j^-1.
    const Quat qa = qi * qj.conjugate();
    const T log_sa = pi[7] - pj[7];
    const Vec3 ta = ti - ceres::exp(log_sa) * (qa * tj);
    // E = M^-1 * A.
    const Quat mq = inv_q.cast<T>();
    Quat qe = mq * qa;
    if (qe.w() < T(0)) qe.coeffs() = -qe.coeffs();
    const T log_se = log_sa - T(log_s);
    const Vec3 te = ceres::exp(-T(log_s)) * (mq * (ta - t.cast<T>()));
    const T w(weight);
    residual[0] = w * T(2) * qe.x();
    residual[1] = w * T(2) * qe.y();
    residual[2] = w * T(2) * qe.z();
    residual[3] = w * te.x();
    residual[4] = w * te.y();
    residual[5] = w * te.z();
    residual[6] = w * log_se;
    return true;
  }

  static ceres::CostFunction* Create(const Sim3d& measured, double weight) {
    return new ceres::AutoDiffCostFunction<Sim3EdgeCost, 7, 8, 8>(
        new Sim3EdgeCost(measured, weight));
  }

  Eigen::Quaterniond inv_q;
  Eigen::Vector3d t;
  double log_s;
  double weight;
};

}  // namespace

PoseGraphSummary OptimizePoseGraph(const std::vector<PoseGraphEdge>& edges,
                                   const std::vector<int>& fixed,
                                   const PoseGraphOptions& options,
                                   std::vector<Sim3d>* poses) {
  THROW_CHECK(options.Check());
  THROW_CHECK(poses != nullptr);
  const int n = static_cast<int>(poses->size());
  std::vector<PoseBlock> blocks(n);
  for (int k = 0; k < n; ++k) blocks[k] = ToBlock((*poses)[k]);
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::ProductManifold<ceres::QuaternionManifold, ceres::EuclideanManifold<4>> manifold{
      ceres::QuaternionManifold(), ceres::EuclideanManifold<4>()};
  std::vector<char> used(n, 0);
  for (const PoseGraphEdge& e : edges) {
    THROW_CHECK(e.i >= 0 && e.i < n && e.j >= 0 && e.j < n && e.i != e.j);
    problem.AddResidualBlock(Sim3EdgeCost::Create(e.i_from_j, e.weight), nullptr,
                             blocks[e.i].data(), blocks[e.j].data());
    used[e.i] = used[e.j] = 1;
  }
  PoseGraphSummary summary;
  if (edges.empty()) return summary;
  for (int k = 0; k < n; ++k) {
    if (used[k]) problem.SetManifold(blocks[k].data(), &manifold);
  }
  for (int k : fixed) {
    THROW_CHECK(k >= 0 && k < n);
    if (used[k]) problem.SetParameterBlockConstant(blocks[k].data());
  }
  ceres::Solver::Options solver_options;
  SetCommonSolverOptions(&solver_options);
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  if (!ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
    solver_options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  }
  ceres::Solver::Summary ceres_summary;
  ceres::Solve(solver_options, &problem, &ceres_summary);
  summary.solved = ceres_summary.IsSolutionUsable();
  summary.initial_cost = ceres_summary.initial_cost;
  summary.final_cost = ceres_summary.final_cost;
  summary.iterations = static_cast<int>(ceres_summary.iterations.size());
  if (!summary.solved) return summary;
  for (int k = 0; k < n; ++k) {
    if (used[k]) (*poses)[k] = FromBlock(blocks[k]);
  }
  return summary;
}

}  // namespace slamdb
