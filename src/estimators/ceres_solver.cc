#include "estimators/ceres_solver.h"

#include <ceres/types.h>

namespace slamdb {

void SetCommonSolverOptions(ceres::Solver::Options* options) {
  options->minimizer_type = ceres::TRUST_REGION;
  options->trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  options->num_threads = 1;
  options->logging_type = ceres::SILENT;
  options->minimizer_progress_to_stdout = false;
}

void SetSchurLinearSolver(int num_free_poses, int max_free_poses_for_dense,
                          ceres::Solver::Options* options) {
  options->linear_solver_type = ceres::DENSE_SCHUR;
  if (num_free_poses <= max_free_poses_for_dense) return;
  if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
    options->linear_solver_type = ceres::SPARSE_SCHUR;
    options->sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  } else if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) {
    options->linear_solver_type = ceres::SPARSE_SCHUR;
    options->sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  }
}

}  // namespace slamdb
