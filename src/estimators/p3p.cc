#include "estimators/p3p.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

namespace slamdb {
namespace {

// The depths (distances along unit rays) lambda satisfy, for each pair ij,
//   lambda_i^2 - 2 b_ij lambda_i lambda_j + lambda_j^2 = a_ij
// with a_ij the squared world distance and b_ij the rays' cosine.
struct PairTerms {
  double a12, a13, a23;
  double b12, b13, b23;
};

// The cofactor matrix of a symmetric 3x3 matrix (column i: the cross
// product of the other two columns, in cyclic order).
Eigen::Matrix3d Cofactors(const Eigen::Matrix3d& M) {
  Eigen::Matrix3d C;
  C << M.col(1).cross(M.col(2)), M.col(2).cross(M.col(0)),
      M.col(0).cross(M.col(1));
  return C;
}

// One real root of x^3 + c2 x^2 + c1 x + c0 (the largest when all three
// are real), polished by one Newton step.
double CubicRoot(double c2, double c1, double c0) {
  const double p = c1 - c2 * c2 / 3.0;
  const double q = (2.0 * c2 * c2 * c2 - 9.0 * c2 * c1) / 27.0 + c0;
  const double discriminant = q * q / 4.0 + p * p * p / 27.0;
  double x = 0;
  if (discriminant > 0) {
    const double r = std::sqrt(discriminant);
    x = std::cbrt(-q / 2.0 + r) + std::cbrt(-q / 2.0 - r) - c2 / 3.0;
  } else {
    const double arg =
        std::clamp(3.0 * q / (2.0 * p) * std::sqrt(-3.0 / p), -1.0, 1.0);
    x = 2.0 * std::sqrt(-p / 3.0) * std::cos(std::acos(arg) / 3.0) - c2 / 3.0;
  }
  const double f = ((x + c2) * x + c1) * x + c0;
  const double df = (3.0 * x + 2.0 * c2) * x + c1;
  if (df != 0) x -= f / df;
  return x;
}

// Gauss-Newton on the three pair equations; stops once they hold.
void RefineDepths(const PairTerms& t, Eigen::Vector3d* lambda) {
  for (int iteration = 0; iteration < 5; ++iteration) {
    const double l1 = (*lambda)(0), l2 = (*lambda)(1), l3 = (*lambda)(2);
    const Eigen::Vector3d r(l1 * l1 - 2.0 * t.b12 * l1 * l2 + l2 * l2 - t.a12,
                            l1 * l1 - 2.0 * t.b13 * l1 * l3 + l3 * l3 - t.a13,
                            l2 * l2 - 2.0 * t.b23 * l2 * l3 + l3 * l3 - t.a23);
    if (r.lpNorm<1>() < 1e-10 * (t.a12 + t.a13 + t.a23)) return;
    Eigen::Matrix3d J;
    J << 2.0 * (l1 - t.b12 * l2), 2.0 * (l2 - t.b12 * l1), 0.0,  //
        2.0 * (l1 - t.b13 * l3), 0.0, 2.0 * (l3 - t.b13 * l1),   //
        0.0, 2.0 * (l2 - t.b23 * l3), 2.0 * (l3 - t.b23 * l2);
    const double det = J.determinant();
    if (!(std::abs(det) > 0)) return;
    *lambda -= J.inverse() * r;
  }
}

// The two eigenvectors (columns) and eigenvalues of the non-zero
// eigenvalues of a symmetric 3x3 matrix of rank 2, the eigenvalue of larger
// magnitude first.
bool RankTwoEigen(const Eigen::Matrix3d& M, Eigen::Matrix<double, 3, 2>* E,
                  double* sigma1, double* sigma2) {
  // det(M) = 0: the characteristic polynomial is s (s^2 - trace s + minors).
  const double trace = M.trace();
  const double minors = M(0, 0) * M(1, 1) - M(0, 1) * M(0, 1) +
                        M(0, 0) * M(2, 2) - M(0, 2) * M(0, 2) +
                        M(1, 1) * M(2, 2) - M(1, 2) * M(1, 2);
  const double root = std::sqrt(trace * trace / 4.0 - minors);
  if (!std::isfinite(root)) return false;
  *sigma1 = trace / 2.0 + root;
  *sigma2 = trace / 2.0 - root;
  if (std::abs(*sigma1) < std::abs(*sigma2)) std::swap(*sigma1, *sigma2);
  // (M - sigma I) v = 0 with v = (x, y, 1): the first two rows by Cramer.
  const double sigmas[2] = {*sigma1, *sigma2};
  for (int k = 0; k < 2; ++k) {
    const double s = sigmas[k];
    const double det = (M(0, 0) - s) * (M(1, 1) - s) - M(0, 1) * M(0, 1);
    const double x = (s * M(0, 2) + M(0, 1) * M(1, 2) - M(0, 2) * M(1, 1)) / det;
    const double y = (s * M(1, 2) + M(0, 1) * M(0, 2) - M(0, 0) * M(1, 2)) / det;
    E->col(k) = Eigen::Vector3d(x, y, 1.0).normalized();
  }
  return E->allFinite();
}

// Roots tau of a tau^2 + b tau + c = 0 (the stable pair of formulas), the
// double root once.
int QuadraticRoots(double a, double b, double c, double roots[2]) {
  const double discriminant = b * b - 4.0 * a * c;
  if (discriminant < -1e-12) return 0;
  const double sq = std::sqrt(std::max(0.0, discriminant));
  roots[0] = b > 0 ? 2.0 * c / (-b - sq) : 2.0 * c / (-b + sq);
  if (discriminant < 1e-12) return 1;
  roots[1] = c / (a * roots[0]);
  return 2;
}

}  // namespace

std::vector<Rigid3d> SolveP3P(const std::array<Eigen::Vector3d, 3>& rays,
                              const std::array<Eigen::Vector3d, 3>& points) {
  std::vector<Rigid3d> poses;
  const Eigen::Vector3d y1 = rays[0].normalized();
  const Eigen::Vector3d y2 = rays[1].normalized();
  const Eigen::Vector3d y3 = rays[2].normalized();
  const Eigen::Vector3d d12 = points[0] - points[1];
  const Eigen::Vector3d d13 = points[0] - points[2];
  PairTerms t;
  t.a12 = d12.squaredNorm();
  t.a13 = d13.squaredNorm();
  t.a23 = (points[1] - points[2]).squaredNorm();
  t.b12 = y1.dot(y2);
  t.b13 = y1.dot(y3);
  t.b23 = y2.dot(y3);

  // World triangle frame; collinear or coincident points have none.
  Eigen::Matrix3d world_frame;
  world_frame << d12, d13, d12.cross(d13);
  const double scale = std::max(t.a12, t.a13);
  if (!(std::abs(world_frame.determinant()) > 1e-12 * scale * scale)) {
    return poses;
  }
  const Eigen::Matrix3d world_frame_inverse = world_frame.inverse();

  // The two conics of the pair equations, D1 (from 12 and 23) and D2 (from
  // 13 and 23); a degenerate member D1 + gamma D2 (det = 0) splits into two
  // planes through the origin of depth space.
  Eigen::Matrix3d D1, D2;
  D1 << t.a23, -t.a23 * t.b12, 0.0,             //
      -t.a23 * t.b12, t.a23 - t.a12, t.a12 * t.b23,  //
      0.0, t.a12 * t.b23, -t.a12;
  D2 << t.a23, 0.0, -t.a23 * t.b13,             //
      0.0, -t.a13, t.a13 * t.b23,                   //
      -t.a23 * t.b13, t.a13 * t.b23, t.a23 - t.a13;
  // det(D1 + gamma D2) = c3 gamma^3 + c2 gamma^2 + c1 gamma + c0, with the
  // mixed terms as sums of entries times cofactors.
  const Eigen::Matrix3d cof1 = Cofactors(D1);
  const Eigen::Matrix3d cof2 = Cofactors(D2);
  const double c3 = D2.col(0).dot(cof2.col(0));
  const double c2 = (D1.array() * cof2.array()).sum();
  const double c1 = (D2.array() * cof1.array()).sum();
  const double c0 = D1.col(0).dot(cof1.col(0));
  if (!(std::abs(c3) > 0)) return poses;
  const double gamma = CubicRoot(c2 / c3, c1 / c3, c0 / c3);
  const Eigen::Matrix3d D0 = D1 + gamma * D2;

  Eigen::Matrix<double, 3, 2> E;
  double sigma1 = 0, sigma2 = 0;
  if (!RankTwoEigen(D0, &E, &sigma1, &sigma2)) return poses;
  const double ratio = -sigma2 / sigma1;
  if (!(ratio >= 0)) return poses;
  const double s = std::sqrt(ratio);

  for (const double sign : {1.0, -1.0}) {
    // One plane u . lambda = 0 of the degenerate conic.
    const Eigen::Vector3d u = E.col(0) - sign * s * E.col(1);
    // Express the depth of larger coefficient by the other two; tau is the
    // ratio of the remaining two, from a quadratic.
    const bool by_second = std::abs(u(0)) < std::abs(u(1));
    double a = 0, b = 0, c = 0, w0 = 0, w1 = 0;
    if (by_second) {  // lambda2 = lambda1 (w0 + w1 tau), tau = lambda3 / lambda1.
      w0 = -u(0) / u(1);
      w1 = -u(2) / u(1);
      a = t.a23 - t.a13 - t.a13 * w1 * w1 + 2.0 * t.a13 * t.b23 * w1;
      b = -2.0 * t.a23 * t.b13 - 2.0 * t.a13 * w0 * w1 +
          2.0 * t.a13 * t.b23 * w0;
      c = t.a23 - t.a13 * w0 * w0;
    } else {  // lambda1 = lambda2 (w0 + w1 tau), tau = lambda3 / lambda2.
      w0 = -u(1) / u(0);
      w1 = -u(2) / u(0);
      a = (t.a13 - t.a12) * w1 * w1 + 2.0 * t.a12 * t.b13 * w1 - t.a12;
      b = 2.0 * (t.a13 - t.a12) * w0 * w1 - 2.0 * t.a13 * t.b12 * w1 +
          2.0 * t.a12 * t.b13 * w0;
      c = (t.a13 - t.a12) * w0 * w0 - 2.0 * t.a13 * t.b12 * w0 + t.a13;
    }
    double taus[2];
    const int num_taus = QuadraticRoots(a, b, c, taus);
    for (int k = 0; k < num_taus; ++k) {
      const double tau = taus[k];
      if (!(tau > 0)) continue;
      Eigen::Vector3d lambda;
      if (by_second) {
        lambda(0) = std::sqrt(t.a13 / (tau * (tau - 2.0 * t.b13) + 1.0));
        lambda(2) = tau * lambda(0);
        lambda(1) = lambda(0) * (w0 + w1 * tau);
      } else {
        lambda(1) = std::sqrt(t.a23 / (tau * (tau - 2.0 * t.b23) + 1.0));
        lambda(2) = tau * lambda(1);
        lambda(0) = lambda(1) * (w0 + w1 * tau);
      }
      if (!lambda.allFinite() || !(lambda.minCoeff() > 0)) continue;
      RefineDepths(t, &lambda);
      // The camera-frame triangle equals the rotated world triangle.
      const Eigen::Vector3d v1 = lambda(0) * y1 - lambda(1) * y2;
      const Eigen::Vector3d v2 = lambda(0) * y1 - lambda(2) * y3;
      Eigen::Matrix3d camera_frame;
      camera_frame << v1, v2, v1.cross(v2);
      const Eigen::Matrix3d R = camera_frame * world_frame_inverse;
      const Eigen::Vector3d translation = lambda(0) * y1 - R * points[0];
      if (!R.allFinite() || !translation.allFinite()) continue;
      poses.emplace_back(Eigen::Quaterniond(R), translation);
    }
  }
  return poses;
}

}  // namespace slamdb
