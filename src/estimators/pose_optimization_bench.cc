// Benchmark of OptimizePoseMotionOnly against the Ceres implementation it
// replaced (kept below, unchanged, as the baseline of the same run).
//
// For 300, 600 and 1000 synthetic observations with 20% outliers it prints
// the mean wall time per call of both solvers, the largest pose difference
// between them (rotation angle and camera-center distance), how many
// observations they classify differently, and the same differences to the
// Ceres code run with tight tolerances (untimed). Deterministic inputs;
// timings vary with the machine.
//
// Usage: pose_optimization_bench [num_scenes (default 20)]
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include <ceres/ceres.h>

#include "estimators/bundle_adjustment.h"
#include "estimators/cost_functions.h"
#include "estimators/pose_optimization_ceres.h"
#include "util/check.h"

namespace slamdb {
namespace {

PoseOptimizationResult CeresBaseline(
    const std::vector<PoseObservation>& observations, const Eigen::Matrix3d& K,
    const Rigid3d& initial_cam_from_world,
    const PoseOptimizationOptions& options) {
  return OptimizePoseMotionOnlyCeres(observations, K, initial_cam_from_world,
                                     options, /*converge_tightly=*/false);
}

PoseOptimizationResult CeresTight(
    const std::vector<PoseObservation>& observations, const Eigen::Matrix3d& K,
    const Rigid3d& initial_cam_from_world,
    const PoseOptimizationOptions& options) {
  return OptimizePoseMotionOnlyCeres(observations, K, initial_cam_from_world,
                                     options, /*converge_tightly=*/true);
}

Eigen::Matrix3d BenchK() {
  Eigen::Matrix3d K;
  K << 500, 0, 320, 0, 510, 240, 0, 0, 1;
  return K;
}

Eigen::Vector3d RandomUnitVector(std::mt19937* rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  return Eigen::Vector3d(normal(*rng), normal(*rng), normal(*rng)).normalized();
}

Rigid3d Perturb(const Rigid3d& pose, double angle_deg, double translation,
                std::mt19937* rng) {
  const Eigen::Quaterniond delta(
      Eigen::AngleAxisd(angle_deg * M_PI / 180.0, RandomUnitVector(rng)));
  return Rigid3d(delta * pose.rotation,
                 pose.translation + translation * RandomUnitVector(rng));
}

struct BenchProblem {
  std::vector<PoseObservation> observations;
  Rigid3d start;
};

// Points 4-8 m in front of a random camera at octaves 0-3 with 0.5 px *
// 1.2^octave noise; 20% displaced by 15-40 sigma. The start is 2 deg and
// 0.2 m off, as a motion-model prediction.
BenchProblem MakeBenchProblem(int num_points, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.5);
  std::uniform_int_distribution<int> octave_dist(0, 3);
  const Rigid3d cam_from_world = Perturb(Rigid3d(), 60, 3.0, &rng);
  const Rigid3d world_from_cam = cam_from_world.Inverse();
  BenchProblem problem;
  for (int i = 0; i < num_points; ++i) {
    const double z = 4.0 + 4.0 * uni(rng);
    const Eigen::Vector2d uv_true(20 + 600 * uni(rng), 20 + 440 * uni(rng));
    PoseObservation obs;
    obs.point3d =
        world_from_cam * Eigen::Vector3d((uv_true.x() - 320) / 500 * z,
                                         (uv_true.y() - 240) / 510 * z, z);
    obs.octave = octave_dist(rng);
    const double sigma = std::pow(1.2, obs.octave);
    obs.uv = uv_true + sigma * Eigen::Vector2d(noise(rng), noise(rng));
    if (uni(rng) < 0.2) {
      const double angle = 2 * M_PI * uni(rng);
      obs.uv += sigma * (15 + 25 * uni(rng)) *
                Eigen::Vector2d(std::cos(angle), std::sin(angle));
    }
    problem.observations.push_back(obs);
  }
  problem.start = Perturb(cam_from_world, 2.0, 0.2, &rng);
  return problem;
}

using Solver = PoseOptimizationResult (*)(const std::vector<PoseObservation>&,
                                          const Eigen::Matrix3d&,
                                          const Rigid3d&,
                                          const PoseOptimizationOptions&);

// Mean seconds per call of `solver` over `problems`, each solved `repeats`
// times; the results of the first repetition go to `results`.
double TimeSolver(Solver solver, const std::vector<BenchProblem>& problems,
                  int repeats, std::vector<PoseOptimizationResult>* results) {
  const PoseOptimizationOptions options;
  results->clear();
  const auto begin = std::chrono::steady_clock::now();
  for (int r = 0; r < repeats; ++r) {
    for (const BenchProblem& problem : problems) {
      PoseOptimizationResult result =
          solver(problem.observations, BenchK(), problem.start, options);
      if (r == 0) results->push_back(std::move(result));
    }
  }
  const auto end = std::chrono::steady_clock::now();
  return std::chrono::duration<double>(end - begin).count() /
         (repeats * static_cast<double>(problems.size()));
}

// Largest rotation (deg) and camera-center (m) differences between `a` and
// `b`, and the number of observations they classify differently.
struct Differences {
  double rotation_deg = 0;
  double center = 0;
  int mask = 0;
};

Differences Compare(const std::vector<PoseOptimizationResult>& a,
                    const std::vector<PoseOptimizationResult>& b) {
  Differences d;
  for (size_t k = 0; k < a.size(); ++k) {
    d.rotation_deg = std::max(d.rotation_deg,
                              RotationAngleDeg(a[k].cam_from_world.rotation,
                                               b[k].cam_from_world.rotation));
    d.center = std::max(d.center, (a[k].cam_from_world.Inverse().translation -
                                   b[k].cam_from_world.Inverse().translation)
                                      .norm());
    for (size_t i = 0; i < a[k].inlier_mask.size(); ++i) {
      d.mask += a[k].inlier_mask[i] != b[k].inlier_mask[i];
    }
  }
  return d;
}

int Main(int argc, char** argv) {
  const int num_scenes = argc > 1 ? std::max(1, std::atoi(argv[1])) : 20;
  std::printf("%d scenes per size, 20%% outliers, start 2 deg / 0.2 m off\n",
              num_scenes);
  std::printf("%5s %9s %9s %7s | %-33s | %-33s\n", "", "", "", "",
              "new vs Ceres baseline", "new vs Ceres tight (1e-15)");
  std::printf("%5s %9s %9s %7s | %10s %10s %4s %5s | %10s %10s %4s %5s\n",
              "obs", "new_ms", "ceres_ms", "speedup", "rot_deg", "center_m",
              "mask", "ok", "rot_deg", "center_m", "mask", "ok");
  for (const int num_points : {300, 600, 1000}) {
    std::vector<BenchProblem> problems;
    for (int s = 0; s < num_scenes; ++s) {
      problems.push_back(MakeBenchProblem(num_points, 1000 + s));
    }
    std::vector<PoseOptimizationResult> fast;
    std::vector<PoseOptimizationResult> baseline;
    std::vector<PoseOptimizationResult> tight;
    // Warm-up (and the tight reference, untimed), then the measured runs.
    TimeSolver(&OptimizePoseMotionOnly, problems, 1, &fast);
    TimeSolver(&CeresBaseline, problems, 1, &baseline);
    TimeSolver(&CeresTight, problems, 1, &tight);
    const double fast_s =
        TimeSolver(&OptimizePoseMotionOnly, problems, 20, &fast);
    const double ceres_s = TimeSolver(&CeresBaseline, problems, 5, &baseline);
    int ok_baseline = 0;
    int ok_tight = 0;
    for (size_t k = 0; k < problems.size(); ++k) {
      ok_baseline += fast[k].success && baseline[k].success;
      ok_tight += fast[k].success && tight[k].success;
    }
    const Differences to_baseline = Compare(fast, baseline);
    const Differences to_tight = Compare(fast, tight);
    std::printf(
        "%5d %9.4f %9.4f %7.1f | %10.2e %10.2e %4d %2d/%-2d | %10.2e %10.2e "
        "%4d %2d/%-2d\n",
        num_points, 1e3 * fast_s, 1e3 * ceres_s, ceres_s / fast_s,
        to_baseline.rotation_deg, to_baseline.center, to_baseline.mask,
        ok_baseline, num_scenes, to_tight.rotation_deg, to_tight.center,
        to_tight.mask, ok_tight, num_scenes);
  }
  return 0;
}

}  // namespace
}  // namespace slamdb

int main(int argc, char** argv) { return slamdb::Main(argc, argv); }
