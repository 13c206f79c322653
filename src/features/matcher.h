// Matching of ORB descriptors, after ORB-SLAM's ORBmatcher: the Hamming
// distance, the two-view search used by map initialization, the search of
// projected map points in a frame, and a brute-force matcher for
// relocalization and recovery.
//
// Every threshold comes from an options struct, defaulted to ORB-SLAM's
// values, so that a caller can tighten or relax them (the recovery worker
// re-runs matching with its own, e.g. halved, distance thresholds and
// ratios) without touching this code.
//
// Descriptors are flat blobs of kDescriptorBytes bytes per keypoint, in
// keypoint order (as OrbExtractor::Extract and FrameRecord store them).
// Positions are undistorted pixels (Keypoint::u, v).
//
// Thread safety: all functions are pure (no hidden state) and may run
// concurrently; results are deterministic, ties broken by lower index.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "features/keypoint.h"
#include "features/keypoint_grid.h"

namespace slamdb {

// ORB-SLAM's descriptor distance thresholds: TH_LOW for matches that must be
// reliable without geometry (initialization, relocalization), TH_HIGH once a
// pose prediction has narrowed the search.
constexpr int kThLow = 50;
constexpr int kThHigh = 100;
// Bins of the rotation-consistency histogram (12 degrees each).
constexpr int kRotationHistogramBins = 30;

// Number of differing bits between two kDescriptorBytes-byte descriptors.
int HammingDistance(const uint8_t* a, const uint8_t* b);

// Pointer to descriptor i of a flat blob. i must be in range.
inline const uint8_t* DescriptorAt(const std::vector<uint8_t>& descriptors,
                                   size_t i) {
  return descriptors.data() + i * kDescriptorBytes;
}

// Rotation consistency as in ORB-SLAM: each match votes with its rotation
// (reference angle minus current angle, degrees, any range) into num_bins
// bins over [0, 360); matches in the three most voted bins are kept, the
// second and third only when they have at least a tenth of the first's
// votes. Returns one flag per input, true = consistent. num_bins >= 1.
std::vector<bool> RotationConsistencyMask(const std::vector<float>& rotation_deg,
                                          int num_bins = kRotationHistogramBins);

// Options of SearchForInitialization; defaults are ORB-SLAM's monocular
// initializer's.
struct InitializationMatchOptions {
  // Search radius (pixels) around each reference keypoint's position (or
  // around its window center when one is given).
  double window_radius = 100.0;
  // Best distance must be below nn_ratio times the second best.
  double nn_ratio = 0.9;
  // Largest accepted Hamming distance.
  int max_distance = kThLow;
  // Apply RotationConsistencyMask to the matches.
  bool check_orientation = true;
  int histogram_bins = kRotationHistogramBins;
  // Reference keypoints above this octave are not matched (ORB-SLAM uses
  // octave 0 only); negative: all octaves.
  int max_octave = 0;
  // Candidates must have the reference keypoint's octave.
  bool same_octave = true;

  bool Check() const;
};

// Matches the keypoints of a reference frame to those of the current frame
// by descriptor within a window around the reference position, for two-view
// initialization. Each current keypoint is matched at most once (the
// closest descriptor wins). window_centers, when given, has one entry per
// reference keypoint: where to center its window (ORB-SLAM passes the
// positions matched in the previous attempt). Fills ref_to_cur (size of
// ref_keypoints; current keypoint index or -1) and returns the number of
// matches.
int SearchForInitialization(
    const std::vector<Keypoint>& ref_keypoints,
    const std::vector<uint8_t>& ref_descriptors,
    const std::vector<Keypoint>& cur_keypoints,
    const std::vector<uint8_t>& cur_descriptors,
    const InitializationMatchOptions& options, std::vector<int>* ref_to_cur,
    const std::vector<Eigen::Vector2d>* window_centers = nullptr);

// A map point as predicted in the current frame.
struct ProjectedPoint {
  // Predicted undistorted position in the current frame.
  double u = 0, v = 0;
  // Predicted pyramid level (from the point's distance, ORB-SLAM's
  // PredictScale).
  int octave = 0;
  // Multiplies the search radius of this point (ORB-SLAM widens the window
  // for oblique views: 4.0 vs 2.5); 1 for none.
  double radius_scale = 1.0;
  // The point's keypoint angle in the frame it was last seen in, for the
  // rotation check; negative: unknown (the point is then not checked).
  float angle_deg = -1.f;
  std::array<uint8_t, kDescriptorBytes> descriptor{};
};

// Options of SearchByProjection; defaults are ORB-SLAM's local-map search.
struct ProjectionMatchOptions {
  // Search radius in pixels at octave 0; a point predicted at octave l is
  // searched within radius_factor * radius_scale * scale_factor^l.
  double radius_factor = 4.0;
  // Must equal OrbOptions::scale_factor of the frame's extractor.
  double scale_factor = 1.2;
  // Candidate keypoints have octaves in
  // [predicted - octaves_below, predicted + octaves_above].
  int octaves_below = 1;
  int octaves_above = 0;
  // Ratio test between the best and second best candidate, applied (as in
  // ORB-SLAM) only when both are at the same octave.
  double nn_ratio = 0.8;
  int max_distance = kThHigh;
  // Apply RotationConsistencyMask to the matches of points with a known
  // angle (ORB-SLAM does when tracking from the last frame).
  bool check_orientation = false;
  int histogram_bins = kRotationHistogramBins;

  bool Check() const;
};

// Finds each projected point among the current frame's keypoints: the
// closest descriptor among the keypoints within the point's radius and
// octave range. Keypoints with keypoint_available[i] == false (e.g. already
// matched to another point) are skipped; nullptr means all are available.
// A keypoint goes to at most one point, the one with the smallest distance
// (then the lower point index); the others get -1. `grid` must be built
// over `keypoints`. Fills point_to_keypoint (size of points; keypoint index
// or -1) and returns the number of matches.
int SearchByProjection(const std::vector<ProjectedPoint>& points,
                       const std::vector<Keypoint>& keypoints,
                       const std::vector<uint8_t>& descriptors,
                       const KeypointGrid& grid,
                       const ProjectionMatchOptions& options,
                       std::vector<int>* point_to_keypoint,
                       const std::vector<bool>* keypoint_available = nullptr);

// A match between descriptor index_a of one set and index_b of another.
struct DescriptorMatch {
  int index_a = -1;
  int index_b = -1;
  int distance = 0;
};

// Options of MatchDescriptors; defaults are ORB-SLAM's relocalization.
struct DescriptorMatchOptions {
  // Best distance must be below nn_ratio times the second best (1 disables
  // the test; a set with one descriptor passes it).
  double nn_ratio = 0.75;
  int max_distance = kThLow;
  // Keep a match only when a is also b's best match in the other direction
  // (which makes matches one-to-one); otherwise several a may share a b.
  bool mutual = true;

  bool Check() const;
};

// Brute-force matching of every descriptor of a against all of b, no
// geometry: for relocalization and recovery. Matches are sorted by index_a.
std::vector<DescriptorMatch> MatchDescriptors(
    const std::vector<uint8_t>& descriptors_a,
    const std::vector<uint8_t>& descriptors_b,
    const DescriptorMatchOptions& options);

// The index of the descriptor with the least median distance to the others
// (ORB-SLAM's ComputeDistinctiveDescriptors: the representative descriptor
// of a map point seen several times); -1 for an empty blob.
int MedianDescriptorIndex(const std::vector<uint8_t>& descriptors);

}  // namespace slamdb
