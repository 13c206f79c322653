// Bag-of-words vectors of a frame's ORB descriptors (after DBoW2's
// BowVector and FeatureVector): a sparse tf-idf vector over the words of a
// Vocabulary, and the frame's keypoints grouped by vocabulary node, which
// narrows descriptor matching between two frames to keypoints under the same
// node.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

namespace slamdb {

using word_t = uint32_t;
using node_t = uint32_t;

// (word, weight) sorted by word, weights L1-normalized (they sum to 1).
struct BowVector {
  std::vector<std::pair<word_t, float>> entries;

  bool empty() const { return entries.empty(); }
  size_t size() const { return entries.size(); }
};

// (node, keypoint indices ascending) sorted by node.
struct FeatureVector {
  std::vector<std::pair<node_t, std::vector<int>>> entries;
};

// DBoW2's L1 score of two L1-normalized vectors, 1 - |a - b|_1 / 2: 1 for
// equal vectors, 0 for vectors without a common word.
inline double ScoreL1(const BowVector& a, const BowVector& b) {
  double sum = 0;
  auto ia = a.entries.begin();
  auto ib = b.entries.begin();
  while (ia != a.entries.end() && ib != b.entries.end()) {
    if (ia->first < ib->first) {
      ++ia;
    } else if (ib->first < ia->first) {
      ++ib;
    } else {
      const double va = ia->second, vb = ib->second;
      sum += va + vb - (va > vb ? va - vb : vb - va);
      ++ia;
      ++ib;
    }
  }
  return 0.5 * sum;
}

}  // namespace slamdb
