// A vocabulary tree of binary words for ORB descriptors (Galvez-Lopez and
// Tardos, "Bags of Binary Words for Fast Place Recognition in Image
// Sequences", T-RO 2012; DBoW2, which ORB-SLAM uses, is not in Debian).
//
// The tree has `levels` levels below the root, each node up to `branching`
// children made by k-means++ with the Hamming distance and bitwise-majority
// centres; the leaves are the words. A word's weight is its inverse document
// frequency in the training images, log(N / N_word); a frame's BoW vector is
// the sum of its descriptors' word weights, L1-normalized (DBoW2's TF_IDF).
//
// The file format (Save/Load): little-endian, the magic "SLAMDBV1", then
// branching, levels, node count, word count (uint32 each); per node its
// first child, child count (uint32 each), word (int32, -1 for inner nodes)
// and centre (32 bytes); per word its weight (float32); and a 64-bit FNV-1a
// hash of everything before it, so a truncated or corrupt file is refused.
//
// Thread safety: immutable after Train/Load; Transform may run from any
// number of threads. Deterministic: Train gives the same tree for the same
// descriptors, images and options.
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "features/keypoint.h"
#include "place/bow_vector.h"

namespace slamdb {

struct VocabularyOptions {
  int branching = 10;
  int levels = 5;
  // k-means iterations per node at most (stops early when stable).
  int max_iterations = 10;
  uint32_t seed = 0;

  bool Check() const;
};

class Vocabulary {
 public:
  Vocabulary() = default;

  // Trains on `descriptors` (flat, kDescriptorBytes each); image_of[i] is
  // the training image of descriptor i (0..num_images-1), for the weights.
  // Throws std::invalid_argument on empty or inconsistent input.
  static Vocabulary Train(const std::vector<uint8_t>& descriptors,
                          const std::vector<int>& image_of, int num_images,
                          const VocabularyOptions& options);

  // Throws InputError "<name>: <problem>" for an unreadable,
  // truncated, corrupt or foreign file.
  static Vocabulary Load(const std::string& path);
  static Vocabulary FromBytes(const uint8_t* data, size_t size,
                              const std::string& name);
  // Writes through a temporary file and a rename (no half-written file).
  // Throws InputError naming the file.
  void Save(const std::string& path) const;
  std::vector<uint8_t> ToBytes() const;

  bool empty() const { return nodes_.empty(); }
  int branching() const { return branching_; }
  int levels() const { return levels_; }
  int NumWords() const { return static_cast<int>(word_weights_.size()); }
  int NumNodes() const { return static_cast<int>(nodes_.size()); }
  float WordWeight(word_t word) const { return word_weights_[word]; }

  // The word of one descriptor (a leaf reached by the nearest centre at each
  // level; ties to the lower child).
  word_t WordOf(const uint8_t* descriptor) const;

  // The BoW vector of `num` descriptors (flat) and, when `features` is not
  // null, their indices grouped by their node `levels_up` levels above the
  // leaves (counted from the deepest level; a shallower leaf is its own
  // node). Precondition: !empty().
  void Transform(const uint8_t* descriptors, size_t num, int levels_up,
                 BowVector* bow, FeatureVector* features) const;

 private:
  struct Node {
    std::array<uint8_t, kDescriptorBytes> centre{};
    uint32_t first_child = 0;
    uint32_t num_children = 0;
    int32_t word = -1;
  };

  // Descends from the root; returns the leaf, and in *at_depth the node on
  // the way at `depth` (or the leaf when shallower).
  node_t Descend(const uint8_t* descriptor, int depth, node_t* at_depth) const;
  void Grow(node_t node, int depth, std::vector<int> members,
            const std::vector<uint8_t>& descriptors, std::mt19937* rng);

  int branching_ = 0;
  int levels_ = 0;
  int max_iterations_ = 0;  // Training only.
  std::vector<Node> nodes_;  // nodes_[0] is the root; siblings contiguous.
  std::vector<float> word_weights_;
};

}  // namespace slamdb
