// A uniform grid over the undistorted positions of one frame's keypoints,
// for "which keypoints lie within r pixels of (u, v)" queries.
#pragma once

#include <vector>

#include "features/keypoint.h"

namespace slamdb {

// Thread safety: immutable after construction; concurrent queries are safe.
// The grid copies what it needs (positions and octaves), so it does not
// refer to the keypoint vector after construction. Indices it returns are
// positions in that vector.
class KeypointGrid {
 public:
  // Default cell side: ORB-SLAM's 64 x 48 cells over a 640 x 480 image.
  static constexpr double kDefaultCellSize = 10.0;

  KeypointGrid() = default;
  // Bins keypoints by (u, v); the grid spans their bounding box, so
  // undistorted positions outside the image are fine. cell_size > 0.
  explicit KeypointGrid(const std::vector<Keypoint>& keypoints,
                        double cell_size = kDefaultCellSize);

  // Indices, ascending, of the keypoints whose (u, v) lies within `radius`
  // (Euclidean, inclusive) of (u, v) and whose octave is in
  // [min_octave, max_octave]; a negative bound means no bound on that side.
  std::vector<int> FeaturesInArea(double u, double v, double radius,
                                  int min_octave = -1,
                                  int max_octave = -1) const;
  // The same into `found` (cleared first), so that a caller querying many
  // times reuses one buffer instead of allocating per query.
  void FeaturesInArea(double u, double v, double radius, int min_octave,
                      int max_octave, std::vector<int>* found) const;

  int NumKeypoints() const { return static_cast<int>(u_.size()); }

 private:
  // Cell coordinate of a position, clamped to the grid.
  int CellX(double u) const;
  int CellY(double v) const;

  double cell_size_ = kDefaultCellSize;
  double min_u_ = 0, min_v_ = 0;
  int num_cols_ = 0, num_rows_ = 0;
  // Keypoint indices of all cells, cell by cell (row-major), each cell's
  // ascending: cell c holds cell_items_[cell_start_[c], cell_start_[c + 1]).
  // Two flat arrays instead of a vector per cell: building the grid is a
  // counting sort without an allocation per cell (it is built for every
  // frame the tracker and the recovery worker see).
  std::vector<int> cell_start_;
  std::vector<int> cell_items_;
  std::vector<float> u_, v_;
  std::vector<int> octave_;
};

}  // namespace slamdb
