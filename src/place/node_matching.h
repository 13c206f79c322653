// Descriptor matching narrowed by the vocabulary (ORB-SLAM's SearchByBoW):
// keypoints of two frames are compared only when they fall under the same
// vocabulary node (FeatureVector), so matching two frames costs about
// n^2 / nodes distance computations instead of n^2.
#pragma once

#include <utility>
#include <vector>

#include "features/matcher.h"
#include "place/bow_vector.h"
#include "scene/map.h"

namespace slamdb {

struct NodeMatchOptions {
  int max_distance = kThLow;
  // Best distance below nn_ratio times the second best (ORB-SLAM: 0.75).
  double nn_ratio = 0.75;
  // Keep only matches in the three dominant rotation bins.
  bool check_orientation = true;

  bool Check() const { return max_distance >= 0 && nn_ratio > 0 && nn_ratio <= 1; }
};

// For each keypoint i of `a` with usable_a[i], the closest keypoint of `b`
// (with usable_b) under the same node, when it passes the distance and ratio
// tests; a keypoint of b goes to the closest of the keypoints of a choosing
// it (ties: the first). Returns (index in a, index in b) sorted by index in b.
// usable_a / usable_b have one entry per keypoint (empty: all usable).
std::vector<std::pair<int, int>> MatchUnderSameNodes(
    const FeatureVector& nodes_a, const FrameFeatures& a, const std::vector<bool>& usable_a,
    const FeatureVector& nodes_b, const FrameFeatures& b, const std::vector<bool>& usable_b,
    const NodeMatchOptions& options);

// Per keypoint of `keyframe`: it observes a point that is still in `map`
// (the usable mask of a keyframe whose map points are to be matched).
std::vector<bool> MappedKeypoints(const Map& map, const Keyframe& keyframe);

}  // namespace slamdb
