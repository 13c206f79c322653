// Generic, deterministic RANSAC with chi-square (MSAC / ORB-SLAM) scoring.
//
// An estimator holds its data and provides:
//
//   class Estimator {
//    public:
//     using Model = ...;                     // default constructible, copyable
//     static constexpr int kMinNumSamples = ...;
//     int NumData() const;
//     // Appends the models fitting the data at `sample` (zero or more; a
//     // degenerate sample gives none). With local refinement enabled it is
//     // also called with more than kMinNumSamples indices (all the inliers),
//     // for a least-squares fit.
//     void Estimate(const std::vector<int>& sample,
//                   std::vector<Model>* models) const;
//     // Squared errors of every datum under `model`, in the squared unit of
//     // options.sigma (pixels^2, say), datum-major: k >= 1 errors per datum
//     // (k = 2 for symmetric transfer errors), so size() == k * NumData().
//     void Residuals(const Model& model,
//                    std::vector<double>* squared_errors) const;
//   };
//
// Scoring (ORB-SLAM's CheckHomography / CheckFundamental): each error e is
// normalized, chi2 = e / sigma^2; it adds (score_chi2 - chi2) to the score of
// the model when chi2 <= inlier_chi2. A datum is an inlier when all its k
// errors pass. With score_chi2 == inlier_chi2 this is MSAC (maximizing the
// score minimizes the truncated quadratic cost). The model with the highest
// score wins; ties keep the first found.
//
// Sampling uses std::mt19937_64 (portable by the standard) with portable
// rejection sampling, so a seed gives the same samples on every platform.
// Not thread-safe per call state; concurrent calls on const estimators are
// fine.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

#include "util/check.h"

namespace slamdb {

struct RansacOptions {
  // The loop stops at max_num_iterations, or earlier once at least
  // min_num_iterations have run and the adaptive count for `confidence` is
  // reached. min == max runs a fixed budget (ORB-SLAM's 200 samples).
  int min_num_iterations = 0;
  int max_num_iterations = 1000;
  // Probability of drawing at least one all-inlier sample, used by the
  // adaptive iteration count; 1 disables early termination.
  double confidence = 0.99;
  // Standard deviation of the measurement noise, in the unit of the square
  // root of the estimator's residuals.
  double sigma = 1.0;
  // Chi-square inlier threshold for each normalized error (5.991: 95% of a
  // 2-DoF error; 3.841: 1 DoF).
  double inlier_chi2 = 5.991;
  // Score constant: a passing error adds score_chi2 - chi2 to the score.
  double score_chi2 = 5.991;
  // After sampling, refit on the inliers of the best model up to this many
  // times, keeping a refit only when it scores higher (LO-RANSAC-style).
  int num_local_refinements = 0;
  uint64_t random_seed = 0;

  bool Check() const {
    return min_num_iterations >= 0 && max_num_iterations > 0 &&
           min_num_iterations <= max_num_iterations && confidence > 0.0 &&
           confidence <= 1.0 && sigma > 0.0 && inlier_chi2 > 0.0 &&
           score_chi2 >= inlier_chi2 && num_local_refinements >= 0;
  }
};

template <typename Model>
struct RansacResult {
  // A model was found with at least kMinNumSamples inliers.
  bool success = false;
  Model model{};
  double score = 0.0;
  int num_inliers = 0;
  // One entry per datum: 1 for the inliers of `model`.
  std::vector<char> inlier_mask;
  // Samples drawn (local refinements not included).
  int num_iterations = 0;
};

// Draws distinct indices uniformly with a fixed, portable random sequence.
class RandomSampler {
 public:
  explicit RandomSampler(uint64_t seed) : rng_(seed) {}

  // A uniform integer in [0, n). Precondition: n > 0.
  uint64_t UniformInt(uint64_t n) {
    THROW_CHECK_GT(n, 0u);
    const uint64_t max = std::mt19937_64::max();  // 2^64 - 1, min() == 0.
    const uint64_t limit = max - (max % n + 1) % n;  // Multiple of n, minus 1.
    uint64_t x;
    do {
      x = rng_();
    } while (x > limit);
    return x % n;
  }

  // `k` distinct indices of [0, n) in draw order (partial Fisher-Yates over a
  // pool that persists between calls). Precondition: 0 <= k <= n.
  void Sample(int n, int k, std::vector<int>* sample) {
    THROW_CHECK_LE(k, n);
    THROW_CHECK_GE(k, 0);
    if (static_cast<int>(pool_.size()) != n) {
      pool_.resize(n);
      std::iota(pool_.begin(), pool_.end(), 0);
    }
    sample->resize(k);
    for (int j = 0; j < k; ++j) {
      const int r = j + static_cast<int>(UniformInt(n - j));
      std::swap(pool_[j], pool_[r]);
      (*sample)[j] = pool_[j];
    }
  }

 private:
  std::mt19937_64 rng_;
  std::vector<int> pool_;
};

namespace internal {

// Scores residuals as described at the top of this file; fills `mask` (one
// entry per datum) and returns the score. Precondition: residuals.size() is a
// positive multiple of num_data.
inline double ScoreResiduals(const std::vector<double>& squared_errors,
                             int num_data, const RansacOptions& options,
                             std::vector<char>* mask, int* num_inliers) {
  THROW_CHECK_GT(num_data, 0);
  const size_t k = squared_errors.size() / static_cast<size_t>(num_data);
  THROW_CHECK_MSG(k >= 1 && k * num_data == squared_errors.size(),
                  "residuals " << squared_errors.size() << " for " << num_data
                               << " data");
  const double inv_sigma2 = 1.0 / (options.sigma * options.sigma);
  mask->assign(num_data, 0);
  *num_inliers = 0;
  double score = 0.0;
  for (int i = 0; i < num_data; ++i) {
    bool inlier = true;
    for (size_t j = 0; j < k; ++j) {
      const double chi2 = squared_errors[i * k + j] * inv_sigma2;
      if (chi2 <= options.inlier_chi2) {  // False for NaN.
        score += options.score_chi2 - chi2;
      } else {
        inlier = false;
      }
    }
    if (inlier) {
      (*mask)[i] = 1;
      ++*num_inliers;
    }
  }
  return score;
}

// Samples needed to draw one all-inlier sample of `sample_size` with
// probability `confidence`, given an inlier ratio; capped at `max`.
inline int RequiredIterations(int num_inliers, int num_data, int sample_size,
                              double confidence, int max) {
  if (confidence >= 1.0 || num_inliers <= 0) return max;
  const double inlier_ratio = static_cast<double>(num_inliers) / num_data;
  const double all_inliers = std::pow(inlier_ratio, sample_size);
  if (all_inliers >= 1.0) return 1;
  const double denom = std::log1p(-all_inliers);
  if (denom >= 0.0) return max;  // Ratio too small to represent.
  const double n = std::ceil(std::log1p(-confidence) / denom);
  return n >= max ? max : std::max(1, static_cast<int>(n));
}

}  // namespace internal

// Runs RANSAC on `estimator`; see the top of this file.
// Precondition: options.Check() (CheckError otherwise). Too few data or no
// model gives success == false, never an exception.
template <typename Estimator>
RansacResult<typename Estimator::Model> Ransac(const Estimator& estimator,
                                               const RansacOptions& options) {
  using Model = typename Estimator::Model;
  THROW_CHECK(options.Check());
  constexpr int kSampleSize = Estimator::kMinNumSamples;
  static_assert(kSampleSize > 0, "kMinNumSamples must be positive");

  RansacResult<Model> result;
  const int num_data = estimator.NumData();
  result.inlier_mask.assign(std::max(num_data, 0), 0);
  if (num_data < kSampleSize) return result;

  RandomSampler sampler(options.random_seed);
  std::vector<int> sample;
  std::vector<Model> models;
  std::vector<double> residuals;
  std::vector<char> mask;
  bool have_model = false;
  double best_score = -std::numeric_limits<double>::infinity();
  int required = options.max_num_iterations;

  auto consider = [&](const Model& model) {
    residuals.clear();
    estimator.Residuals(model, &residuals);
    int num_inliers = 0;
    const double score =
        internal::ScoreResiduals(residuals, num_data, options, &mask,
                                 &num_inliers);
    if (!have_model || score > best_score) {
      have_model = true;
      best_score = score;
      result.model = model;
      result.score = score;
      result.num_inliers = num_inliers;
      result.inlier_mask = mask;
      return true;
    }
    return false;
  };

  for (int it = 0; it < options.max_num_iterations; ++it) {
    if (it >= options.min_num_iterations && it >= required) break;
    sampler.Sample(num_data, kSampleSize, &sample);
    models.clear();
    estimator.Estimate(sample, &models);
    for (const Model& model : models) {
      if (consider(model)) {
        required = internal::RequiredIterations(
            result.num_inliers, num_data, kSampleSize, options.confidence,
            options.max_num_iterations);
      }
    }
    result.num_iterations = it + 1;
  }

  for (int r = 0; r < options.num_local_refinements && have_model; ++r) {
    if (result.num_inliers <= kSampleSize) break;
    std::vector<int> inliers;
    inliers.reserve(result.num_inliers);
    for (int i = 0; i < num_data; ++i) {
      if (result.inlier_mask[i]) inliers.push_back(i);
    }
    models.clear();
    estimator.Estimate(inliers, &models);
    const double before = best_score;
    for (const Model& model : models) consider(model);
    if (!(best_score > before)) break;
  }

  result.success = have_model && result.num_inliers >= kSampleSize;
  return result;
}

}  // namespace slamdb
