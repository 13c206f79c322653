#include "estimators/two_view.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <set>
#include <vector>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "estimators/ransac.h"
#include "geometry/triangulation.h"
#include "util/check.h"

namespace slamdb {
namespace {

constexpr int kWidth = 640;
constexpr int kHeight = 480;

Eigen::Matrix3d TestK() {
  Eigen::Matrix3d K;
  K << 500, 0, 320,
       0, 500, 240,
       0, 0, 1;
  return K;
}

Rigid3d CamFromWorld(double angle_deg, const Eigen::Vector3d& axis,
                     const Eigen::Vector3d& center) {
  const Eigen::Quaterniond q(
      Eigen::AngleAxisd(angle_deg * M_PI / 180.0, axis.normalized()));
  return Rigid3d(q, -(q * center));
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

// Matches between a reference camera at identity and `cam_from_world`, with
// pixel noise on both sides and a fraction of the current points replaced by
// random pixels.
struct SyntheticPair {
  Rigid3d cam_from_world;
  std::vector<Eigen::Vector3d> points3d;  // True points, one per match.
  std::vector<PixelMatch> matches;
  std::vector<char> is_outlier;
};

SyntheticPair MakePair(const std::function<Eigen::Vector3d(std::mt19937*)>& sample_point,
                       const Rigid3d& cam_from_world, int num_points,
                       double noise_px, double outlier_ratio, unsigned seed) {
  const Eigen::Matrix3d K = TestK();
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_px);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto in_image = [](const Eigen::Vector2d& p) {
    return p.x() >= 0 && p.x() < kWidth && p.y() >= 0 && p.y() < kHeight;
  };
  SyntheticPair pair;
  pair.cam_from_world = cam_from_world;
  while (static_cast<int>(pair.matches.size()) < num_points) {
    const Eigen::Vector3d X = sample_point(&rng);
    const Eigen::Vector3d x1 = X;
    const Eigen::Vector3d x2 = cam_from_world * X;
    if (x1.z() <= 0.1 || x2.z() <= 0.1) continue;
    const Eigen::Vector2d p1 = (K * x1).hnormalized();
    const Eigen::Vector2d p2 = (K * x2).hnormalized();
    if (!in_image(p1) || !in_image(p2)) continue;
    const bool outlier = u01(rng) < outlier_ratio;
    Eigen::Vector2d q1 = p1 + Eigen::Vector2d(noise(rng), noise(rng));
    Eigen::Vector2d q2 = p2 + Eigen::Vector2d(noise(rng), noise(rng));
    if (outlier) q2 = Eigen::Vector2d(u01(rng) * kWidth, u01(rng) * kHeight);
    pair.points3d.push_back(X);
    pair.matches.emplace_back(q1, q2);
    pair.is_outlier.push_back(outlier ? 1 : 0);
  }
  return pair;
}

// Random points in a box 2 to 6 m in front of the reference camera.
Eigen::Vector3d BoxPoint(std::mt19937* rng) {
  std::uniform_real_distribution<double> x(-3.0, 3.0), y(-2.0, 2.0), z(2.0, 6.0);
  return Eigen::Vector3d(x(*rng), y(*rng), z(*rng));
}

// Points on a desk below a camera pitched down by 40 degrees.
Eigen::Vector3d DeskPoint(std::mt19937* rng) {
  std::uniform_real_distribution<double> a(-2.5, 2.5), b(-2.0, 2.0);
  const double pitch = 40.0 * M_PI / 180.0;
  const Eigen::Vector3d origin(0.0, 0.3, 3.0);
  const Eigen::Vector3d across(1.0, 0.0, 0.0);
  const Eigen::Vector3d away(0.0, -std::sin(pitch), std::cos(pitch));
  return origin + a(*rng) * across + b(*rng) * away;
}

// Checks the recovered pose and structure against the truth.
struct Tolerances {
  double rotation_deg = 0.1;
  double direction_deg = 1.0;
  // Relative 3-D point errors (after scaling by the true baseline).
  double median_point_error = 0.01;
  double p95_point_error = 0.05;
};

void ExpectReconstruction(const SyntheticPair& pair, const TwoViewResult& result,
                          const Tolerances& tol = Tolerances()) {
  ASSERT_TRUE(result.success) << TwoViewFailureName(result.failure) << " best "
                              << result.best_num_consistent << " second "
                              << result.second_best_num_consistent << " inliers "
                              << result.num_inliers << " parallax " << result.parallax_deg;
  EXPECT_EQ(result.failure, TwoViewFailure::kNone);
  EXPECT_LT(RotationAngleDeg(result.cam_from_world.rotation,
                             pair.cam_from_world.rotation),
            tol.rotation_deg);
  EXPECT_NEAR(result.cam_from_world.translation.norm(), 1.0, 1e-9);
  EXPECT_LT(AngleDeg(result.cam_from_world.translation,
                     pair.cam_from_world.translation),
            tol.direction_deg);

  // Structure up to scale: the estimate's baseline is 1.
  const double scale = pair.cam_from_world.translation.norm();
  const size_t n = pair.matches.size();
  ASSERT_EQ(result.triangulated.size(), n);
  ASSERT_EQ(result.points3d.size(), n);
  ASSERT_EQ(result.inlier_mask.size(), n);
  int num_true_inliers = 0, inliers_triangulated = 0, outliers_triangulated = 0;
  int outliers_in_mask = 0;
  std::vector<double> relative_errors, true_depths;
  for (size_t i = 0; i < n; ++i) {
    if (pair.is_outlier[i]) {
      outliers_triangulated += result.triangulated[i];
      outliers_in_mask += result.inlier_mask[i];
      continue;
    }
    ++num_true_inliers;
    true_depths.push_back(pair.points3d[i].z() / scale);
    if (!result.triangulated[i]) {
      EXPECT_EQ(result.points3d[i], Eigen::Vector3d::Zero());
      continue;
    }
    ++inliers_triangulated;
    relative_errors.push_back((result.points3d[i] * scale - pair.points3d[i]).norm() /
                              pair.points3d[i].norm());
  }
  int num_triangulated = 0;
  for (char t : result.triangulated) num_triangulated += t;
  EXPECT_EQ(num_triangulated, result.num_triangulated);
  EXPECT_GE(result.num_triangulated, 50);
  EXPECT_LE(outliers_triangulated, 2);
  EXPECT_LE(outliers_in_mask, 5);
  EXPECT_GE(inliers_triangulated, 0.9 * num_true_inliers);
  ASSERT_FALSE(relative_errors.empty());
  std::sort(relative_errors.begin(), relative_errors.end());
  EXPECT_LT(relative_errors[relative_errors.size() / 2], tol.median_point_error);
  EXPECT_LT(relative_errors[relative_errors.size() * 95 / 100], tol.p95_point_error);

  std::sort(true_depths.begin(), true_depths.end());
  const double true_median_depth = true_depths[true_depths.size() / 2];
  EXPECT_NEAR(result.median_depth, true_median_depth, 0.05 * true_median_depth);
  EXPECT_GT(result.median_parallax_deg, 1.0);
  EXPECT_GE(result.parallax_deg, 1.0);
}

TEST(TwoView, GeneralSceneUsesFundamental) {
  const SyntheticPair pair =
      MakePair(BoxPoint, CamFromWorld(6.0, Eigen::Vector3d(0.3, 1.0, 0.2),
                                      Eigen::Vector3d(0.5, -0.1, 0.15)),
               300, 0.5, 0.2, 1);
  const TwoViewResult result = InitializeTwoView(pair.matches, TestK());
  EXPECT_EQ(result.model, TwoViewModel::kFundamental);
  EXPECT_LT(result.homography_ratio, 0.40);
  ExpectReconstruction(pair, result);
}

// Random motions with a 0.4-0.6 m baseline. The fundamental matrix has 7
// degrees of freedom where a calibrated pose has 5, so the linear estimate is
// several times less accurate than the statistical limit on some scenes
// (sideways motion: up to ~5 degrees in translation direction against ~0.5 for
// a Sampson-optimal pose; the caller's bundle adjustment closes the gap).
// Tolerances here catch wrong hypotheses and lost robustness, not accuracy.
Tolerances SweepTolerances() {
  Tolerances tol;
  tol.rotation_deg = 0.35;
  tol.direction_deg = 7.0;
  tol.median_point_error = 0.04;
  tol.p95_point_error = 0.12;
  return tol;
}

Rigid3d RandomMotion(unsigned seed, double baseline) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Vector3d axis(u(rng), u(rng), u(rng));
  const Eigen::Vector3d center(baseline + 0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng));
  return CamFromWorld(4.0 + 2.0 * u(rng), axis, center);
}

TEST(TwoView, GeneralSceneManySeeds) {
  for (unsigned seed = 10; seed < 30; ++seed) {
    SCOPED_TRACE(seed);
    const SyntheticPair pair = MakePair(BoxPoint, RandomMotion(seed, 0.5), 300, 0.5, 0.2, seed);
    TwoViewOptions options;
    options.random_seed = seed;
    const TwoViewResult result = InitializeTwoView(pair.matches, TestK(), options);
    EXPECT_EQ(result.model, TwoViewModel::kFundamental);
    ExpectReconstruction(pair, result, SweepTolerances());
  }
}

TEST(TwoView, PlanarSceneManySeeds) {
  // A plane has two decompositions that both put the points in front of the
  // cameras; cheirality tells them apart only when the second one puts
  // enough points behind. Otherwise the initializer must refuse (kAmbiguous),
  // never return the wrong one.
  int num_success = 0;
  for (unsigned seed = 50; seed < 60; ++seed) {
    SCOPED_TRACE(seed);
    const SyntheticPair pair = MakePair(DeskPoint, RandomMotion(seed, 0.4), 300, 0.5, 0.2, seed);
    TwoViewOptions options;
    options.random_seed = seed;
    const TwoViewResult result = InitializeTwoView(pair.matches, TestK(), options);
    EXPECT_EQ(result.model, TwoViewModel::kHomography);
    EXPECT_GT(result.homography_ratio, 0.45);
    if (!result.success) {
      EXPECT_EQ(result.failure, TwoViewFailure::kAmbiguous)
          << TwoViewFailureName(result.failure);
      EXPECT_GE(result.second_best_num_consistent, 0.75 * result.best_num_consistent);
      continue;
    }
    ++num_success;
    ExpectReconstruction(pair, result, SweepTolerances());
  }
  EXPECT_GE(num_success, 8);
}

TEST(TwoView, ResultDoesNotDependOnTheRansacSeed) {
  // The fixed scenes above meet the tight tolerances for any RANSAC seed, not
  // by a lucky draw of samples.
  const SyntheticPair general =
      MakePair(BoxPoint, CamFromWorld(6.0, Eigen::Vector3d(0.3, 1.0, 0.2),
                                      Eigen::Vector3d(0.5, -0.1, 0.15)),
               300, 0.5, 0.2, 1);
  const SyntheticPair planar =
      MakePair(DeskPoint, CamFromWorld(4.0, Eigen::Vector3d(0.2, 1.0, 0.1),
                                       Eigen::Vector3d(0.4, 0.05, 0.1)),
               300, 0.5, 0.2, 2);
  for (uint64_t seed = 100; seed < 105; ++seed) {
    SCOPED_TRACE(seed);
    TwoViewOptions options;
    options.random_seed = seed;
    ExpectReconstruction(general, InitializeTwoView(general.matches, TestK(), options));
    ExpectReconstruction(planar, InitializeTwoView(planar.matches, TestK(), options));
  }
}

TEST(TwoView, PlanarSceneUsesHomography) {
  const SyntheticPair pair =
      MakePair(DeskPoint, CamFromWorld(4.0, Eigen::Vector3d(0.2, 1.0, 0.1),
                                       Eigen::Vector3d(0.4, 0.05, 0.1)),
               300, 0.5, 0.2, 2);
  const TwoViewResult result = InitializeTwoView(pair.matches, TestK());
  EXPECT_EQ(result.model, TwoViewModel::kHomography);
  EXPECT_GT(result.homography_ratio, 0.45);
  ExpectReconstruction(pair, result);
  // The points lie on one plane: their normal is the desk's.
  std::vector<Eigen::Vector3d> points;
  for (size_t i = 0; i < pair.matches.size(); ++i) {
    if (result.triangulated[i] && !pair.is_outlier[i]) {
      points.push_back(result.points3d[i]);
    }
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) mean += p;
  mean /= points.size();
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points) scatter += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  const Eigen::Vector3d normal = eig.eigenvectors().col(0);
  const double pitch = 40.0 * M_PI / 180.0;
  const Eigen::Vector3d true_normal(0.0, std::cos(pitch), std::sin(pitch));
  EXPECT_LT(std::min(AngleDeg(normal, true_normal), AngleDeg(-normal, true_normal)),
            1.0);
}

TEST(TwoView, PureRotationFailsWithNoParallax) {
  struct Case {
    double noise_px;
    double outlier_ratio;
    Eigen::Vector3d center;  // Zero: pure rotation; 1 cm: next to none.
  };
  const Case cases[] = {{0.5, 0.2, Eigen::Vector3d::Zero()},
                        {0.0, 0.0, Eigen::Vector3d::Zero()},
                        {1.0, 0.3, Eigen::Vector3d::Zero()},
                        {0.5, 0.2, Eigen::Vector3d(0.01, 0.0, 0.0)}};
  unsigned seed = 3;
  for (const Case& c : cases) {
    SCOPED_TRACE(seed);
    const SyntheticPair pair =
        MakePair(BoxPoint, CamFromWorld(5.0, Eigen::Vector3d(0.1, 1.0, -0.2), c.center),
                 300, c.noise_px, c.outlier_ratio, seed++);
    const TwoViewResult result = InitializeTwoView(pair.matches, TestK());
    EXPECT_FALSE(result.success);
    EXPECT_EQ(result.failure, TwoViewFailure::kNoParallax)
        << TwoViewFailureName(result.failure);
    EXPECT_LT(result.parallax_deg, 1.0);
    // No invented pose or structure.
    EXPECT_EQ(result.cam_from_world.translation, Eigen::Vector3d::Zero());
    EXPECT_EQ(result.cam_from_world.rotation.coeffs(),
              Eigen::Quaterniond::Identity().coeffs());
    EXPECT_EQ(result.num_triangulated, 0);
    for (char t : result.triangulated) EXPECT_EQ(t, 0);
  }
}

TEST(TwoView, TooFewMatches) {
  const SyntheticPair pair =
      MakePair(BoxPoint, CamFromWorld(6.0, Eigen::Vector3d(0.3, 1.0, 0.2),
                                      Eigen::Vector3d(0.5, -0.1, 0.15)),
               60, 0.5, 0.0, 4);
  const TwoViewResult result = InitializeTwoView(pair.matches, TestK());
  EXPECT_FALSE(result.success);
  EXPECT_EQ(result.failure, TwoViewFailure::kTooFewMatches);
  EXPECT_EQ(result.model, TwoViewModel::kNone);
  EXPECT_EQ(result.inlier_mask.size(), pair.matches.size());

  TwoViewOptions options;
  options.min_num_matches = 8;
  const std::vector<PixelMatch> seven(pair.matches.begin(), pair.matches.begin() + 7);
  EXPECT_EQ(InitializeTwoView(seven, TestK(), options).failure,
            TwoViewFailure::kTooFewMatches);
  EXPECT_EQ(InitializeTwoView({}, TestK(), options).failure,
            TwoViewFailure::kTooFewMatches);
}

TEST(TwoView, RandomMatchesFail) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<PixelMatch> matches;
  for (int i = 0; i < 300; ++i) {
    matches.emplace_back(Eigen::Vector2d(u(rng) * kWidth, u(rng) * kHeight),
                         Eigen::Vector2d(u(rng) * kWidth, u(rng) * kHeight));
  }
  const TwoViewResult result = InitializeTwoView(matches, TestK());
  EXPECT_FALSE(result.success);
  EXPECT_NE(result.failure, TwoViewFailure::kNone);
  EXPECT_EQ(result.num_triangulated, 0);
}

TEST(TwoView, SmallTriangulationBudgetIsTooFewPoints) {
  // 60 matches of which 20% outliers cannot give 60 triangulated points.
  const SyntheticPair pair =
      MakePair(BoxPoint, CamFromWorld(6.0, Eigen::Vector3d(0.3, 1.0, 0.2),
                                      Eigen::Vector3d(0.5, -0.1, 0.15)),
               60, 0.5, 0.2, 6);
  TwoViewOptions options;
  options.min_num_matches = 50;
  options.min_num_triangulated = 60;
  const TwoViewResult result = InitializeTwoView(pair.matches, TestK(), options);
  EXPECT_FALSE(result.success);
  EXPECT_EQ(result.failure, TwoViewFailure::kTooFewPoints);
  // Asking for fewer points, the same pair initializes.
  options.min_num_triangulated = 30;
  EXPECT_TRUE(InitializeTwoView(pair.matches, TestK(), options).success);
}

TEST(TwoView, DeterministicForASeed) {
  const SyntheticPair pair =
      MakePair(BoxPoint, CamFromWorld(6.0, Eigen::Vector3d(0.3, 1.0, 0.2),
                                      Eigen::Vector3d(0.5, -0.1, 0.15)),
               300, 0.5, 0.3, 7);
  TwoViewOptions options;
  options.random_seed = 42;
  const TwoViewResult a = InitializeTwoView(pair.matches, TestK(), options);
  const TwoViewResult b = InitializeTwoView(pair.matches, TestK(), options);
  ASSERT_TRUE(a.success);
  EXPECT_EQ(a.success, b.success);
  EXPECT_EQ(a.model, b.model);
  EXPECT_EQ(a.homography_ratio, b.homography_ratio);
  EXPECT_EQ(a.homography, b.homography);
  EXPECT_EQ(a.fundamental, b.fundamental);
  EXPECT_EQ(a.cam_from_world.rotation.coeffs(), b.cam_from_world.rotation.coeffs());
  EXPECT_EQ(a.cam_from_world.translation, b.cam_from_world.translation);
  EXPECT_EQ(a.inlier_mask, b.inlier_mask);
  EXPECT_EQ(a.triangulated, b.triangulated);
  for (size_t i = 0; i < a.points3d.size(); ++i) {
    EXPECT_EQ(a.points3d[i], b.points3d[i]);
  }

  // Another seed draws other samples but finds the same motion.
  options.random_seed = 43;
  const TwoViewResult c = InitializeTwoView(pair.matches, TestK(), options);
  ASSERT_TRUE(c.success);
  EXPECT_LT(RotationAngleDeg(a.cam_from_world.rotation, c.cam_from_world.rotation),
            0.1);
}

TEST(TwoView, InvalidArgumentsThrow) {
  TwoViewOptions options;
  options.min_num_matches = 7;
  EXPECT_FALSE(options.Check());
  EXPECT_THROW(InitializeTwoView({}, TestK(), options), CheckError);
  options = TwoViewOptions();
  options.score_chi2 = 1.0;  // Below the inlier thresholds.
  EXPECT_FALSE(options.Check());
  Eigen::Matrix3d bad_K = TestK();
  bad_K(2, 2) = 2.0;
  EXPECT_THROW(InitializeTwoView({}, bad_K), CheckError);
  EXPECT_TRUE(TwoViewOptions().Check());
}

TEST(TwoView, FailureAndModelNames) {
  EXPECT_EQ(TwoViewFailureName(TwoViewFailure::kNoParallax), "no_parallax");
  EXPECT_EQ(TwoViewFailureName(TwoViewFailure::kTooFewMatches), "too_few_matches");
  EXPECT_EQ(TwoViewModelName(TwoViewModel::kHomography), "homography");
}

// Poses for the decomposition tests: true cur_from_ref with |t| = 1.
bool ContainsPose(const std::vector<Rigid3d>& hypotheses, const Rigid3d& truth) {
  for (const Rigid3d& h : hypotheses) {
    if (RotationAngleDeg(h.rotation, truth.rotation) < 1e-6 &&
        (h.translation - truth.translation.normalized()).norm() < 1e-8) {
      return true;
    }
  }
  return false;
}

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(),
       v.z(), 0, -v.x(),
       -v.y(), v.x(), 0;
  return S;
}

TEST(TwoViewGeometry, DecomposeEssentialContainsTruth) {
  for (int k = 0; k < 20; ++k) {
    std::mt19937 rng(100 + k);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const Rigid3d truth = CamFromWorld(30.0 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)),
                                       Eigen::Vector3d(u(rng), u(rng), u(rng)));
    const Eigen::Matrix3d E =
        3.7 * Skew(truth.translation) * truth.rotation.toRotationMatrix();
    const std::array<Rigid3d, 4> four = DecomposeEssential(E);
    EXPECT_TRUE(ContainsPose({four.begin(), four.end()}, truth));
    EXPECT_TRUE(ContainsPose({four.begin(), four.end()},
                             Rigid3d(truth.rotation, -truth.translation)));
  }
}

TEST(TwoViewGeometry, DecomposeHomographyContainsTruth) {
  const Eigen::Matrix3d K = TestK();
  for (int k = 0; k < 20; ++k) {
    std::mt19937 rng(200 + k);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const Rigid3d truth = CamFromWorld(20.0 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)),
                                       Eigen::Vector3d(u(rng), u(rng), u(rng)));
    // Plane n^T X = d in the reference frame.
    const Eigen::Vector3d normal =
        Eigen::Vector3d(0.3 * u(rng), 0.3 * u(rng), -1.0).normalized();
    const double d = 3.0 + u(rng);
    const Eigen::Matrix3d H_euclidean =
        truth.rotation.toRotationMatrix() + truth.translation * normal.transpose() / d;
    // Any scale and sign of the pixel homography.
    const Eigen::Matrix3d H = -0.37 * K * H_euclidean * K.inverse();
    const std::vector<Rigid3d> hypotheses = DecomposeHomography(H, K);
    ASSERT_EQ(hypotheses.size(), 8u);
    EXPECT_TRUE(ContainsPose(hypotheses, truth));
  }
  // A rotation-only homography has no translation to decompose.
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_TRUE(DecomposeHomography(K * R * K.inverse(), K).empty());
}

TEST(TwoViewGeometry, ExactHomographyAndFundamental) {
  const SyntheticPair plane =
      MakePair(DeskPoint, CamFromWorld(4.0, Eigen::Vector3d(0.2, 1.0, 0.1),
                                       Eigen::Vector3d(0.4, 0.05, 0.1)),
               30, 0.0, 0.0, 8);
  std::vector<Eigen::Vector2d> p1, p2;
  for (const PixelMatch& m : plane.matches) {
    p1.push_back(m.first);
    p2.push_back(m.second);
  }
  const std::vector<Eigen::Vector2d> p1_min(p1.begin(), p1.begin() + 4);
  const std::vector<Eigen::Vector2d> p2_min(p2.begin(), p2.begin() + 4);
  for (const auto& [a, b] : {std::make_pair(p1_min, p2_min), std::make_pair(p1, p2)}) {
    const std::optional<Eigen::Matrix3d> H = EstimateHomography(a, b);
    ASSERT_TRUE(H.has_value());
    EXPECT_NEAR(H->norm(), 1.0, 1e-12);
    for (size_t i = 0; i < p1.size(); ++i) {  // Also the points not used.
      EXPECT_LT(((*H * p1[i].homogeneous()).hnormalized() - p2[i]).norm(), 1e-6);
    }
  }
  // Three collinear points of four are degenerate.
  const std::vector<Eigen::Vector2d> collinear = {
      Eigen::Vector2d(0, 0), Eigen::Vector2d(100, 100), Eigen::Vector2d(200, 200),
      Eigen::Vector2d(300, 50)};
  EXPECT_FALSE(EstimateHomography(collinear, collinear).has_value());

  const SyntheticPair box =
      MakePair(BoxPoint, CamFromWorld(6.0, Eigen::Vector3d(0.3, 1.0, 0.2),
                                      Eigen::Vector3d(0.5, -0.1, 0.15)),
               30, 0.0, 0.0, 9);
  std::vector<Eigen::Vector2d> q1, q2;
  for (const PixelMatch& m : box.matches) {
    q1.push_back(m.first);
    q2.push_back(m.second);
  }
  const std::vector<Eigen::Vector2d> q1_min(q1.begin(), q1.begin() + 8);
  const std::vector<Eigen::Vector2d> q2_min(q2.begin(), q2.begin() + 8);
  for (const auto& [a, b] : {std::make_pair(q1_min, q2_min), std::make_pair(q1, q2)}) {
    const std::optional<Eigen::Matrix3d> F = EstimateFundamental(a, b);
    ASSERT_TRUE(F.has_value());
    EXPECT_NEAR(F->determinant(), 0.0, 1e-12);
    for (size_t i = 0; i < q1.size(); ++i) {
      const Eigen::Vector3d line = *F * q1[i].homogeneous();
      EXPECT_LT(std::abs(line.dot(q2[i].homogeneous())) / line.head<2>().norm(), 1e-6);
    }
  }
  const std::vector<Eigen::Vector2d> seven(q1.begin(), q1.begin() + 7);
  EXPECT_FALSE(EstimateFundamental(seven, seven).has_value());
}

// RANSAC itself (ransac.h is header-only; its tests live here). A 2-D line
// a x + b y + c = 0 with a^2 + b^2 = 1.
class LineEstimator {
 public:
  using Model = Eigen::Vector3d;
  static constexpr int kMinNumSamples = 2;

  explicit LineEstimator(std::vector<Eigen::Vector2d> points)
      : points_(std::move(points)) {}
  int NumData() const { return static_cast<int>(points_.size()); }
  void Estimate(const std::vector<int>& sample, std::vector<Model>* models) const {
    // Total least squares through the sample.
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (int i : sample) mean += points_[i];
    mean /= sample.size();
    Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
    for (int i : sample) {
      scatter += (points_[i] - mean) * (points_[i] - mean).transpose();
    }
    if (scatter.trace() < 1e-12) return;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(scatter);
    const Eigen::Vector2d normal = eig.eigenvectors().col(0);
    models->push_back(Eigen::Vector3d(normal.x(), normal.y(), -normal.dot(mean)));
  }
  void Residuals(const Model& line, std::vector<double>* squared_errors) const {
    squared_errors->resize(points_.size());
    for (size_t i = 0; i < points_.size(); ++i) {
      const double d = line.head<2>().dot(points_[i]) + line.z();
      (*squared_errors)[i] = d * d;
    }
  }

 private:
  std::vector<Eigen::Vector2d> points_;
};

std::vector<Eigen::Vector2d> LinePoints(int num_inliers, int num_outliers,
                                        std::vector<char>* is_outlier) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<Eigen::Vector2d> points;
  for (int i = 0; i < num_inliers + num_outliers; ++i) {
    const bool outlier = i < num_outliers;
    const double x = u(rng);
    // y = 0.5 x + 1.
    points.emplace_back(x, outlier ? u(rng) : 0.5 * x + 1.0 + noise(rng));
    is_outlier->push_back(outlier ? 1 : 0);
  }
  return points;
}

TEST(Ransac, FindsLineAmongOutliers) {
  std::vector<char> is_outlier;
  const LineEstimator estimator(LinePoints(70, 30, &is_outlier));
  RansacOptions options;
  options.sigma = 0.01;
  options.inlier_chi2 = 3.841;
  options.score_chi2 = 3.841;
  options.num_local_refinements = 2;
  const RansacResult<Eigen::Vector3d> result = Ransac(estimator, options);
  ASSERT_TRUE(result.success);
  const Eigen::Vector3d truth = Eigen::Vector3d(0.5, -1.0, 1.0) / std::sqrt(1.25);
  const Eigen::Vector3d line = result.model.dot(truth) < 0 ? -result.model : result.model;
  EXPECT_LT((line - truth).norm(), 0.01);
  int wrong = 0;
  for (size_t i = 0; i < is_outlier.size(); ++i) {
    // Outliers can fall near the line by chance: count disagreements.
    wrong += (result.inlier_mask[i] == is_outlier[i]);
  }
  EXPECT_LE(wrong, 6);
  EXPECT_GE(result.num_inliers, 64);
  // Adaptive stopping: 70% inliers and 2-point samples need few iterations.
  EXPECT_LT(result.num_iterations, 50);
  EXPECT_GT(result.num_iterations, 0);

  // A fixed budget runs it all.
  options.min_num_iterations = options.max_num_iterations = 300;
  EXPECT_EQ(Ransac(estimator, options).num_iterations, 300);
}

TEST(Ransac, DeterministicForASeed) {
  std::vector<char> is_outlier;
  const LineEstimator estimator(LinePoints(40, 60, &is_outlier));
  RansacOptions options;
  options.sigma = 0.01;
  options.random_seed = 9;
  const RansacResult<Eigen::Vector3d> a = Ransac(estimator, options);
  const RansacResult<Eigen::Vector3d> b = Ransac(estimator, options);
  ASSERT_TRUE(a.success);
  EXPECT_EQ(a.model, b.model);
  EXPECT_EQ(a.inlier_mask, b.inlier_mask);
  EXPECT_EQ(a.num_iterations, b.num_iterations);
  EXPECT_EQ(a.score, b.score);
}

TEST(Ransac, TooFewDataFails) {
  const LineEstimator estimator({Eigen::Vector2d(0, 0)});
  const RansacResult<Eigen::Vector3d> result = Ransac(estimator, RansacOptions());
  EXPECT_FALSE(result.success);
  EXPECT_EQ(result.inlier_mask.size(), 1u);
  RansacOptions bad;
  bad.score_chi2 = 1.0;  // Below inlier_chi2.
  EXPECT_THROW(Ransac(estimator, bad), CheckError);
}

TEST(Ransac, ScoresEveryErrorOfADatum) {
  // Two errors per datum: a datum is an inlier only when both pass, but each
  // passing error scores (ORB-SLAM's CheckHomography).
  RansacOptions options;
  options.inlier_chi2 = 4.0;
  options.score_chi2 = 6.0;
  options.sigma = 2.0;  // chi2 = e / 4.
  std::vector<char> mask;
  int num_inliers = 0;
  const double score = internal::ScoreResiduals({4.0, 8.0, 4.0, 100.0, 20.0, 40.0},
                                                3, options, &mask, &num_inliers);
  // chi2: (1, 2) in; (1, 25) out but 1 scores; (5, 10) out.
  EXPECT_EQ(mask, std::vector<char>({1, 0, 0}));
  EXPECT_EQ(num_inliers, 1);
  EXPECT_DOUBLE_EQ(score, (6 - 1) + (6 - 2) + (6 - 1));
  EXPECT_THROW(internal::ScoreResiduals({1.0, 2.0}, 3, options, &mask, &num_inliers),
               CheckError);
}

TEST(Ransac, SamplerDrawsDistinctUniformIndices) {
  RandomSampler sampler(1), same(1);
  std::vector<int> counts(10, 0);
  std::vector<int> sample, other;
  for (int it = 0; it < 2000; ++it) {
    sampler.Sample(10, 4, &sample);
    same.Sample(10, 4, &other);
    EXPECT_EQ(sample, other);
    EXPECT_EQ(std::set<int>(sample.begin(), sample.end()).size(), 4u);
    for (int i : sample) {
      ASSERT_GE(i, 0);
      ASSERT_LT(i, 10);
      ++counts[i];
    }
  }
  for (int c : counts) EXPECT_NEAR(c, 800, 120);  // 2000 * 4 / 10.
}

}  // namespace
}  // namespace slamdb
