#include "synth/sequence_lookup.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "util/check.h"
#include "util/output_path.h"

namespace slamdb {

std::string CreateImagesFolder(const std::string& sequence_dir) {
  const std::string images_dir = JoinPath(sequence_dir, "images");
  std::error_code ec;
  if (!std::filesystem::create_directory(images_dir, ec)) {
    throw InputError(images_dir + ": cannot create folder: " + ec.message());
  }
  return images_dir;
}

double FramePeriod(const std::vector<double>& times,
                   const std::optional<double>& fps,
                   const std::string& input_dir) {
  const bool has_fps = fps && std::isfinite(*fps) && *fps > 0;
  if (times.size() < 2) {
    if (!has_fps) {
      throw InputError(input_dir +
                       ": one frame and no fps: cannot tell the frame period");
    }
    return 1.0 / *fps;
  }
  std::vector<double> dt(times.size() - 1);
  for (size_t i = 0; i + 1 < times.size(); ++i) dt[i] = times[i + 1] - times[i];
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  const double median = dt[dt.size() / 2];
  THROW_CHECK_GT(median, 0);  // OpenDataset ensures increasing stamps.
  if (has_fps && std::abs(1.0 / *fps - median) < 0.01 * median)
    return 1.0 / *fps;
  return median;
}

double GroundTruthTolerance(double period) {
  return std::min(1e-3, period / 4);
}

GroundTruthLookup::GroundTruthLookup(const std::string& path, double t_end,
                                     double tolerance)
    : tolerance_(tolerance) {
  if (path.empty()) return;
  rows_ = ReadTumTrajectory(path);
  std::stable_sort(rows_.begin(), rows_.end(),
                   [](const StampedPose& a, const StampedPose& b) {
                     return a.timestamp < b.timestamp;
                   });
  while (!rows_.empty() && rows_.back().timestamp > t_end) rows_.pop_back();
}

const StampedPose* GroundTruthLookup::Find(double t) const {
  auto it = std::lower_bound(
      rows_.begin(), rows_.end(), t - tolerance_,
      [](const StampedPose& p, double v) { return p.timestamp < v; });
  if (it != rows_.end() && it->timestamp <= t + tolerance_) return &*it;
  return nullptr;
}

}  // namespace slamdb
