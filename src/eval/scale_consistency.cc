#include "eval/scale_consistency.h"

#include "util/windows.h"

#include <algorithm>
#include <cmath>

#include "eval/associate.h"
#include "eval/median.h"
#include "util/check.h"

namespace slamdb {
namespace {

std::optional<Sim3d> Align(const std::vector<PositionPair>& pairs, size_t first,
                           size_t count, AlignmentType type) {
  std::vector<Eigen::Vector3d> est, gt;
  for (size_t k = first; k < first + count; ++k) {
    est.push_back(pairs[k].estimate);
    gt.push_back(pairs[k].ground_truth);
  }
  return AlignPointSets(est, gt, type);
}

void ComputeWindows(const std::vector<PositionPair>& pairs,
                    const ScaleConsistencyOptions& options,
                    ScaleConsistency* out) {
  for (const IndexSpan& span : WindowSpans(pairs.size(), options.window_poses)) {
    const size_t first = span.first, count = span.count;
    WindowScale window;
    window.first = first;
    window.poses = count;
    window.start_time = pairs[first].timestamp;
    window.end_time = pairs[first + count - 1].timestamp;
    // The scale of a window is always a Sim(3) fit, also when the global
    // alignment is SE(3): it is what measures drift.
    const std::optional<Sim3d> fit =
        Align(pairs, first, count, AlignmentType::kSim3);
    if (fit) window.scale = fit->scale;
    out->windows.push_back(window);
  }
  size_t scaled = 0;
  for (const WindowScale& window : out->windows) {
    if (!window.scale) continue;
    ++scaled;
    if (!out->min_window_scale || *window.scale < *out->min_window_scale)
      out->min_window_scale = window.scale;
    if (!out->max_window_scale || *window.scale > *out->max_window_scale)
      out->max_window_scale = window.scale;
  }
  if (scaled >= 2 && *out->min_window_scale > 0) {
    out->scale_ratio = *out->max_window_scale / *out->min_window_scale;
  }
}

void ComputeStretches(const std::vector<PositionPair>& pairs,
                      const ScaleConsistencyOptions& options,
                      ScaleConsistency* out) {
  std::vector<double> times;
  for (const PositionPair& p : pairs) times.push_back(p.timestamp);
  const Sim3d& align = *out->gt_from_estimate;

  std::vector<double> true_lengths, est_lengths;
  double sum_sq = 0;
  for (const auto& [i, j] : PairsAtDelta(times, options.stretch_seconds,
                                         options.max_time_difference)) {
    const Eigen::Vector3d est = align.scale * (align.rotation *
        (pairs[j].estimate - pairs[i].estimate));
    const Eigen::Vector3d gt = pairs[j].ground_truth - pairs[i].ground_truth;
    sum_sq += (est - gt).squaredNorm();
    true_lengths.push_back(gt.norm());
    est_lengths.push_back(est.norm());
  }
  out->stretches = true_lengths.size();
  if (out->stretches == 0) return;
  out->displacement_rmse = std::sqrt(sum_sq / out->stretches);
  const double min_true = options.min_true_share * Median(true_lengths);
  for (size_t k = 0; k < true_lengths.size(); ++k) {
    if (true_lengths[k] < min_true || true_lengths[k] <= 0) continue;
    ++out->counted_stretches;
    if (est_lengths[k] < options.short_ratio * true_lengths[k])
      ++out->short_stretches;
  }
  if (out->counted_stretches > 0) {
    out->short_stretch_share =
        static_cast<double>(out->short_stretches) / out->counted_stretches;
  }
}

}  // namespace

bool ScaleConsistencyOptions::Check() const {
  return window_poses >= 3 && std::isfinite(stretch_seconds) &&
         stretch_seconds > 0 && std::isfinite(short_ratio) && short_ratio > 0 &&
         std::isfinite(min_true_share) && min_true_share >= 0 &&
         std::isfinite(max_time_difference) && max_time_difference > 0;
}

ScaleConsistency EvaluateScaleConsistency(
    std::vector<PositionPair> pairs, const ScaleConsistencyOptions& options) {
  THROW_CHECK(options.Check());
  std::stable_sort(pairs.begin(), pairs.end(),
                   [](const PositionPair& a, const PositionPair& b) {
                     return a.timestamp < b.timestamp;
                   });
  ScaleConsistency out;
  out.gt_from_estimate = Align(pairs, 0, pairs.size(), options.alignment);
  if (!out.gt_from_estimate) return out;
  double sum_sq = 0;
  for (const PositionPair& p : pairs)
    sum_sq += (*out.gt_from_estimate * p.estimate - p.ground_truth).squaredNorm();
  out.ate_rmse = std::sqrt(sum_sq / pairs.size());
  ComputeWindows(pairs, options, &out);
  ComputeStretches(pairs, options, &out);
  return out;
}

}  // namespace slamdb
