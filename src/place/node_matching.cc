#include "place/node_matching.h"

namespace slamdb {

std::vector<std::pair<int, int>> MatchUnderSameNodes(
    const FeatureVector& nodes_a, const FrameFeatures& a, const std::vector<bool>& usable_a,
    const FeatureVector& nodes_b, const FrameFeatures& b, const std::vector<bool>& usable_b,
    const NodeMatchOptions& options) {
  const int nb = static_cast<int>(b.size());
  std::vector<int> distance_of(nb, 1 << 30);
  std::vector<int> match_of(nb, -1);
  auto ia = nodes_a.entries.begin();
  auto ib = nodes_b.entries.begin();
  while (ia != nodes_a.entries.end() && ib != nodes_b.entries.end()) {
    if (ia->first < ib->first) {
      ++ia;
      continue;
    }
    if (ib->first < ia->first) {
      ++ib;
      continue;
    }
    for (int i : ia->second) {
      if (!usable_a.empty() && !usable_a[i]) continue;
      const uint8_t* d = a.DescriptorOf(i);
      int best = 1 << 30, second = 1 << 30, best_j = -1;
      for (int j : ib->second) {
        if (!usable_b.empty() && !usable_b[j]) continue;
        const int dist = HammingDistance(d, b.DescriptorOf(j));
        if (dist < best) {
          second = best;
          best = dist;
          best_j = j;
        } else if (dist < second) {
          second = dist;
        }
      }
      if (best_j < 0 || best > options.max_distance ||
          best >= options.nn_ratio * second || best >= distance_of[best_j]) {
        continue;
      }
      distance_of[best_j] = best;
      match_of[best_j] = i;
    }
    ++ia;
    ++ib;
  }
  std::vector<std::pair<int, int>> matches;
  std::vector<float> rotations;
  for (int j = 0; j < nb; ++j) {
    if (match_of[j] < 0) continue;
    matches.emplace_back(match_of[j], j);
    rotations.push_back(a.keypoints[match_of[j]].angle_deg - b.keypoints[j].angle_deg);
  }
  if (!options.check_orientation) return matches;
  const std::vector<bool> consistent = RotationConsistencyMask(rotations);
  std::vector<std::pair<int, int>> kept;
  for (size_t k = 0; k < matches.size(); ++k) {
    if (consistent[k]) kept.push_back(matches[k]);
  }
  return kept;
}

std::vector<bool> MappedKeypoints(const Map& map, const Keyframe& keyframe) {
  std::vector<bool> mapped(keyframe.point_ids.size());
  for (size_t i = 0; i < mapped.size(); ++i) {
    mapped[i] = keyframe.point_ids[i] != kInvalidPoint3dId &&
                map.HasPoint(keyframe.point_ids[i]);
  }
  return mapped;
}

}  // namespace slamdb
