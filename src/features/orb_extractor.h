// ORB features on an image pyramid, as ORB-SLAM's ORBextractor does them:
// FAST corners found on every pyramid level (one pass over the level, then a
// retry with a lower threshold in each ORB-SLAM cell left without a corner),
// spread evenly by a quadtree, oriented by intensity centroid and described
// by rBRIEF on the Gaussian-smoothed level. Keypoints are reported at
// level-0 pixels and undistorted through the camera model. The only layer
// that touches OpenCV's feature APIs.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "features/keypoint.h"
#include "geometry/camera.h"

namespace slamdb {

struct OrbOptions {
  // Features wanted over the whole pyramid. Split between levels as
  // ORB-SLAM does: level l gets a share proportional to 1/scale_factor^l (a
  // geometric series), the last level takes the remainder. Extract never
  // returns more; it returns fewer where the image lacks texture.
  int num_features = 1500;
  // Pyramid levels; level l is the input scaled down by scale_factor^l.
  int num_levels = 8;
  double scale_factor = 1.2;
  // FAST threshold of the pass over the whole level (at most
  // kMaxFastThreshold) ...
  int fast_threshold = 20;
  // ... and the one tried again in a cell that got no corner from it.
  int min_fast_threshold = 7;
  // No keypoint closer than this to a level's border (level pixels). At
  // least kMinEdgeThreshold, so that the orientation patch and the
  // descriptor pattern fit inside the level image.
  int edge_threshold = 19;
  // The low-threshold retry works on cells of about this size (level
  // pixels).
  int cell_size = 30;

  bool Check() const;
};

// Largest FAST threshold (intensity difference of 8-bit pixels).
constexpr int kMaxFastThreshold = 255;

// Smallest OrbOptions::edge_threshold: the rotated rBRIEF pattern reaches 18
// pixels from the keypoint.
constexpr int kMinEdgeThreshold = 19;

// Radius in level pixels of the circular patch used for the orientation.
constexpr int kOrientationPatchRadius = 15;

// Scale of each pyramid level, scale_factor^l for l = 0 .. num_levels-1.
std::vector<double> PyramidScaleFactors(int num_levels, double scale_factor);

// Thread safety: an OrbExtractor is immutable after construction; Extract is
// const, keeps its working memory local and may be called from several
// threads at once. Output is a deterministic function of the image and the
// options.
class OrbExtractor {
 public:
  // Throws CheckError unless options.Check().
  explicit OrbExtractor(const OrbOptions& options);

  // Detects and describes features in a grey (CV_8UC1) image, which should
  // have the camera's size. Fills keypoints (raw_u/raw_v: the detection
  // mapped to level-0 pixels with cv::resize's pixel-centre convention,
  // integers at octave 0; u/v: camera.ImageToUndistorted of it; angle_deg in
  // [0, 360); octave = pyramid level) and descriptors
  // (keypoints->size() * kDescriptorBytes bytes, row-major, rBRIEF bit i of
  // byte j is test 8 j + i). Keypoints come level by level, octave 0 first,
  // row-major within a level. Throws CheckError for a non-grey image or a
  // camera without intrinsics.
  void Extract(const cv::Mat& grey, const Camera& camera,
               std::vector<Keypoint>* keypoints,
               std::vector<uint8_t>* descriptors) const;

  const OrbOptions& Options() const { return options_; }

  // Per level l: scale_factor^l, its inverse, its square (the variance
  // factor ORB-SLAM calls sigma^2, used to weight reprojection errors of an
  // octave-l observation) and the inverse square.
  const std::vector<double>& ScaleFactors() const { return scale_factors_; }
  const std::vector<double>& InvScaleFactors() const {
    return inv_scale_factors_;
  }
  const std::vector<double>& LevelSigma2() const { return level_sigma2_; }
  const std::vector<double>& InvLevelSigma2() const {
    return inv_level_sigma2_;
  }
  // The keypoint quota of each level; sums to num_features.
  const std::vector<int>& FeaturesPerLevel() const {
    return features_per_level_;
  }

 private:
  OrbOptions options_;
  std::vector<double> scale_factors_;
  std::vector<double> inv_scale_factors_;
  std::vector<double> level_sigma2_;
  std::vector<double> inv_level_sigma2_;
  std::vector<int> features_per_level_;
  // umax_[v]: half width of the circular orientation patch at row offset v.
  std::vector<int> umax_;
};

// Lower-level steps of Extract, exposed for tests and tools.

// Which vector code a step below may run: kBest, what Extract runs (AVX2
// on x86-64 CPUs that have it), or kBaseline, the 128-bit code every build
// has. The output is the same; tests run both.
enum class SimdCode { kBest, kBaseline };

// A FAST corner of a pyramid level: integer level position and FAST score.
struct FastCorner {
  int x = 0;
  int y = 0;
  float response = 0;
};

// The corners Extract detects on a level (CV_8UC1), in `region`, which must
// lie at least 3 pixels (the FAST circle's radius) inside it (else throws
// CheckError). First FAST with non-maximum suppression over the whole
// region at options.fast_threshold; then, in every cell of the region that
// got no corner from it, FAST on that cell alone at
// options.min_fast_threshold. Cells as ORB-SLAM lays them out:
// round(width / cell_size) columns of ceil(width / columns) pixels, the last
// one clipped to the region, rows alike. Corners can fall on every pixel of
// the region, none outside it, none twice. Against ORB-SLAM, which runs FAST
// on each cell alone: a retried cell gets exactly those corners; any other
// cell the same ones, except that a corner on the cell's border row or
// column may be missing, suppressed by a stronger neighbour across the
// border (so fewer adjacent near-duplicates). Replaces *corners: the first
// pass row-major, then the retried cells' corners in cell order.
void DetectFastCorners(const cv::Mat& level, const cv::Rect& region,
                       const OrbOptions& options,
                       std::vector<FastCorner>* corners);

// cv::FAST (9 of 16, non-maximum suppression) on `rect` grown by its
// 3-pixel radius, bit for bit (positions, scores as response, order: row-
// major), with corners on every pixel of `rect` and none outside it; what
// DetectFastCorners runs for its passes. The grown rect must lie inside
// `level` (CV_8UC1) and threshold in [0, kMaxFastThreshold], else throws
// CheckError. Replaces *corners. `code` as for ComputeOrbDescriptor.
void DetectFastOnRect(const cv::Mat& level, const cv::Rect& rect, int threshold,
                      std::vector<FastCorner>* corners,
                      SimdCode code = SimdCode::kBest);

// Orientation by intensity centroid: the direction in degrees, [0, 360), of
// the vector from (x, y) to the intensity centroid of the circular patch of
// radius kOrientationPatchRadius around it; angles grow from +x towards +y
// (image rows go down). (x, y) must lie at least the radius inside `level`
// (CV_8UC1). `umax` as built by CircularPatchHalfWidths. `code` as for
// ComputeOrbDescriptor.
float IntensityCentroidAngle(const cv::Mat& level, int x, int y,
                             const std::vector<int>& umax,
                             SimdCode code = SimdCode::kBest);

// Half width of each row of the circular patch of the given radius, rows
// 0 .. radius, symmetric under swapping rows and columns.
std::vector<int> CircularPatchHalfWidths(int radius);

// rBRIEF descriptor (kDescriptorBytes bytes to `descriptor`) of the keypoint
// at integer level position (x, y) with orientation angle_deg, on a level
// image already smoothed (ORB: 7x7 Gaussian, sigma 2). (x, y) must lie at
// least kMinEdgeThreshold - 1 pixels inside `smoothed` (CV_8UC1).
void ComputeOrbDescriptor(const cv::Mat& smoothed, int x, int y,
                          float angle_deg, uint8_t* descriptor,
                          SimdCode code = SimdCode::kBest);

}  // namespace slamdb
