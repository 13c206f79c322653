#include "features/keypoint_grid.h"

#include <algorithm>
#include <cmath>

#include "util/check.h"

namespace slamdb {

KeypointGrid::KeypointGrid(const std::vector<Keypoint>& keypoints,
                           double cell_size)
    : cell_size_(cell_size) {
  THROW_CHECK_GT(cell_size, 0.0);
  const int n = static_cast<int>(keypoints.size());
  u_.resize(n);
  v_.resize(n);
  octave_.resize(n);
  if (n == 0) return;
  double max_u = keypoints[0].u, max_v = keypoints[0].v;
  min_u_ = max_u;
  min_v_ = max_v;
  for (int i = 0; i < n; ++i) {
    const Keypoint& kp = keypoints[i];
    THROW_CHECK_MSG(std::isfinite(kp.u) && std::isfinite(kp.v),
                    "keypoint " << i << " has a non-finite position");
    u_[i] = kp.u;
    v_[i] = kp.v;
    octave_[i] = kp.octave;
    min_u_ = std::min(min_u_, static_cast<double>(kp.u));
    min_v_ = std::min(min_v_, static_cast<double>(kp.v));
    max_u = std::max(max_u, static_cast<double>(kp.u));
    max_v = std::max(max_v, static_cast<double>(kp.v));
  }
  // Wild positions (a bad undistortion far outside the image) must not make
  // the grid huge: at most kMaxCells cells a side.
  constexpr double kMaxCells = 1024;
  cell_size_ = std::max(
      {cell_size_, (max_u - min_u_) / kMaxCells, (max_v - min_v_) / kMaxCells});
  num_cols_ = static_cast<int>(std::floor((max_u - min_u_) / cell_size_)) + 1;
  num_rows_ = static_cast<int>(std::floor((max_v - min_v_) / cell_size_)) + 1;
  const size_t num_cells = static_cast<size_t>(num_cols_) * num_rows_;
  std::vector<int> cell_of(n);
  cell_start_.assign(num_cells + 1, 0);
  for (int i = 0; i < n; ++i) {
    cell_of[i] = CellY(v_[i]) * num_cols_ + CellX(u_[i]);
    ++cell_start_[cell_of[i] + 1];
  }
  for (size_t c = 0; c < num_cells; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_items_.resize(n);
  std::vector<int> next(cell_start_.begin(), cell_start_.end() - 1);
  for (int i = 0; i < n; ++i) cell_items_[next[cell_of[i]]++] = i;
}

int KeypointGrid::CellX(double u) const {
  const double c = std::floor((u - min_u_) / cell_size_);
  return static_cast<int>(std::min(std::max(c, 0.0), num_cols_ - 1.0));
}

int KeypointGrid::CellY(double v) const {
  const double c = std::floor((v - min_v_) / cell_size_);
  return static_cast<int>(std::min(std::max(c, 0.0), num_rows_ - 1.0));
}

std::vector<int> KeypointGrid::FeaturesInArea(double u, double v,
                                              double radius, int min_octave,
                                              int max_octave) const {
  std::vector<int> found;
  FeaturesInArea(u, v, radius, min_octave, max_octave, &found);
  return found;
}

void KeypointGrid::FeaturesInArea(double u, double v, double radius,
                                  int min_octave, int max_octave,
                                  std::vector<int>* found_out) const {
  std::vector<int>& found = *found_out;
  found.clear();
  if (u_.empty() || !(radius >= 0) || !std::isfinite(u) || !std::isfinite(v)) {
    return;
  }
  // Cells overlapping the query's bounding square; nothing when it misses
  // the grid altogether.
  const double grid_u1 = min_u_ + num_cols_ * cell_size_;
  const double grid_v1 = min_v_ + num_rows_ * cell_size_;
  if (u + radius < min_u_ || u - radius > grid_u1 || v + radius < min_v_ ||
      v - radius > grid_v1) {
    return;
  }
  const int cx0 = CellX(u - radius), cx1 = CellX(u + radius);
  const int cy0 = CellY(v - radius), cy1 = CellY(v + radius);
  const double r2 = radius * radius;
  for (int cy = cy0; cy <= cy1; ++cy) {
    // Cells cx0..cx1 of a row are consecutive in cell_items_.
    const size_t row = static_cast<size_t>(cy) * num_cols_;
    const int end = cell_start_[row + cx1 + 1];
    for (int k = cell_start_[row + cx0]; k < end; ++k) {
      const int i = cell_items_[k];
      if (min_octave >= 0 && octave_[i] < min_octave) continue;
      if (max_octave >= 0 && octave_[i] > max_octave) continue;
      const double du = u_[i] - u;
      const double dv = v_[i] - v;
      if (du * du + dv * dv <= r2) found.push_back(i);
    }
  }
  std::sort(found.begin(), found.end());
}

}  // namespace slamdb
