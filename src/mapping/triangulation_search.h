// ORB-SLAM's ORBmatcher::SearchForTriangulation: pairs of keypoints of two
// keyframes that observe no map point yet, matched by descriptor under the
// epipolar constraint of the two (known) poses. ORB-SLAM compares only
// keypoints sharing a bag-of-words node; without a vocabulary, every
// unmatched keypoint of the second keyframe within the epipolar band is a
// candidate (found through a strip index, not by testing all pairs), and a
// ratio test between the best and second best candidate takes the place of
// the vocabulary's distinctiveness filter.
//
// Thread safety: pure functions.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "features/matcher.h"
#include "geometry/rigid3.h"
#include "mapping/mapping_context.h"
#include "scene/map.h"

namespace slamdb {

struct TriangulationSearchOptions {
  // Largest accepted Hamming distance (ORB-SLAM: TH_LOW).
  int max_distance = kThLow;
  // The best distance must be below nn_ratio times the second best among
  // the candidates on the epipolar band (1 disables the test).
  double nn_ratio = 0.6;
  // Squared distance of a keypoint to the epipolar line, in pixels, must be
  // below epipolar_chi2 * sigma^2 of its octave (1 DOF, 95%).
  double epipolar_chi2 = 3.84;
  // Keypoints of the second keyframe within sqrt(epipole_min_distance2 *
  // scale^octave) pixels of the epipole are skipped (ORB-SLAM: 100): their
  // rays are nearly parallel to the baseline.
  double epipole_min_distance2 = 100.0;
  // Keep only matches of consistent rotation (RotationConsistencyMask).
  bool check_orientation = true;
  int histogram_bins = kRotationHistogramBins;
  // When > 0, a candidate must also lie within this many pixels of the
  // first keyframe's keypoint (views close in time; 0: anywhere on the line).
  double max_disparity_px = 0;
  // When > 0, a candidate must lie on the part of the epipolar line where
  // the first keyframe's ray projects at depths of at least min_depth (from
  // that depth's projection to the point at infinity, give or take the
  // epipolar band): the candidates of nearer or negative depths, which
  // triangulation would reject or which are wrong, leave the ratio test.
  // Applied where both ends project in front of the second keyframe.
  double min_depth = 0;

  bool Check() const;
};

// The fundamental matrix F21 of two views of one pinhole camera K: an
// undistorted pixel x1 of view 1 and its match x2 in view 2 satisfy
// x2^T F21 x1 = 0 (homogeneous pixels).
Eigen::Matrix3d FundamentalFromPoses(const Rigid3d& cam1_from_world,
                                     const Rigid3d& cam2_from_world,
                                     const Eigen::Matrix3d& K);
// The same from the pose of view 2 relative to view 1.
Eigen::Matrix3d FundamentalFromRelativePose(const Rigid3d& cam2_from_cam1,
                                            const Eigen::Matrix3d& K);

// A match between keypoint idx1 of the first keyframe and idx2 of the second.
struct KeypointPair {
  int idx1 = -1;
  int idx2 = -1;
  int distance = 0;
};

// Matches the keypoints of kf1 and kf2 whose point_ids are unset. Each
// keypoint is in at most one pair (a keypoint of kf2 wanted by several goes
// to the closest descriptor, then the lower idx1). Sorted by idx1.
// Throws CheckError if !options.Check().
std::vector<KeypointPair> SearchForTriangulation(
    const Keyframe& kf1, const Keyframe& kf2, const MappingContext& context,
    const TriangulationSearchOptions& options = TriangulationSearchOptions());

}  // namespace slamdb
