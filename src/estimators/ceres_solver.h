// Ceres solver settings shared by slamdb's bundle adjustments (BundleAdjust,
// RefineIntrinsics).
#pragma once

#include <ceres/solver.h>

namespace slamdb {

// Levenberg-Marquardt trust region, one thread, no logging.
void SetCommonSolverOptions(ceres::Solver::Options* options);

// The Schur linear solver of a problem whose points are eliminated first
// (the caller sets linear_solver_ordering): DENSE_SCHUR up to
// max_free_poses_for_dense free poses, SPARSE_SCHUR above it with
// SuiteSparse, else with Eigen's sparse Cholesky, else DENSE_SCHUR still.
void SetSchurLinearSolver(int num_free_poses, int max_free_poses_for_dense,
                          ceres::Solver::Options* options);

}  // namespace slamdb
