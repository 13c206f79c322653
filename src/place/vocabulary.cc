#include "place/vocabulary.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <stdexcept>

#include "features/matcher.h"
#include "util/check.h"
#include "util/output_path.h"

namespace slamdb {
namespace {

constexpr char kMagic[8] = {'S', 'L', 'A', 'M', 'D', 'B', 'V', '1'};
constexpr size_t kNodeBytes = 3 * sizeof(uint32_t) + kDescriptorBytes;

uint64_t Fnv1a(const uint8_t* data, size_t size) {
  uint64_t hash = 14695981039346656037ull;
  for (size_t i = 0; i < size; ++i) {
    hash ^= data[i];
    hash *= 1099511628211ull;
  }
  return hash;
}

void PutU32(uint32_t value, std::vector<uint8_t>* out) {
  for (int b = 0; b < 4; ++b) out->push_back((value >> (8 * b)) & 0xff);
}

void PutU64(uint64_t value, std::vector<uint8_t>* out) {
  for (int b = 0; b < 8; ++b) out->push_back((value >> (8 * b)) & 0xff);
}

// Reads the fields of a vocabulary file in order; every read checks the
// remaining size first.
class Reader {
 public:
  Reader(const uint8_t* data, size_t size, const std::string& name)
      : data_(data), size_(size), name_(name) {}

  uint32_t U32() {
    Need(4);
    uint32_t value = 0;
    for (int b = 0; b < 4; ++b) value |= uint32_t{data_[pos_ + b]} << (8 * b);
    pos_ += 4;
    return value;
  }
  void Bytes(uint8_t* out, size_t n) {
    Need(n);
    std::memcpy(out, data_ + pos_, n);
    pos_ += n;
  }
  size_t pos() const { return pos_; }
  [[noreturn]] void Fail(const std::string& problem) const {
    throw InputError(name_ + ": " + problem);
  }

 private:
  void Need(size_t n) const {
    if (size_ - pos_ < n) Fail("truncated vocabulary file");
  }
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  const std::string& name_;
};

// Nearest of `centres` (flat) to `descriptor`; ties to the lower index.
int Nearest(const uint8_t* descriptor, const std::vector<uint8_t>& centres) {
  const int k = static_cast<int>(centres.size() / kDescriptorBytes);
  int best = 0, best_distance = 1 << 30;
  for (int c = 0; c < k; ++c) {
    const int d = HammingDistance(descriptor, DescriptorAt(centres, c));
    if (d < best_distance) {
      best_distance = d;
      best = c;
    }
  }
  return best;
}

// k-means++ seeding (Arthur and Vassilvitskii) with the Hamming distance: the
// next centre is a member drawn with probability proportional to the square
// of its distance to the nearest centre so far (DBoW2 draws proportional to
// the distance itself, which puts two seeds in one cluster more often). Fewer than k centres when the members run out of distinct
// descriptors.
std::vector<uint8_t> SeedCentres(const std::vector<int>& members,
                                 const std::vector<uint8_t>& descriptors,
                                 int k, std::mt19937* rng) {
  std::vector<uint8_t> centres;
  const uint8_t* first = DescriptorAt(descriptors, members[(*rng)() % members.size()]);
  centres.insert(centres.end(), first, first + kDescriptorBytes);
  std::vector<int> distance(members.size());
  for (size_t i = 0; i < members.size(); ++i) {
    distance[i] = HammingDistance(DescriptorAt(descriptors, members[i]), first);
  }
  while (static_cast<int>(centres.size() / kDescriptorBytes) < k) {
    uint64_t total = 0;
    for (int d : distance) total += uint64_t(d) * d;
    if (total == 0) break;
    const uint64_t cut = (static_cast<uint64_t>((*rng)()) << 32 | (*rng)()) % total;
    uint64_t running = 0;
    size_t pick = 0;
    for (; pick + 1 < members.size(); ++pick) {
      running += uint64_t(distance[pick]) * distance[pick];
      if (running > cut) break;
    }
    const uint8_t* next = DescriptorAt(descriptors, members[pick]);
    centres.insert(centres.end(), next, next + kDescriptorBytes);
    for (size_t i = 0; i < members.size(); ++i) {
      distance[i] = std::min(
          distance[i], HammingDistance(DescriptorAt(descriptors, members[i]), next));
    }
  }
  return centres;
}

// Bitwise majority of the members' descriptors (a bit is set when at least
// half of them have it, as DBoW2's FORB::meanValue).
void MajorityCentre(const std::vector<int>& members,
                    const std::vector<uint8_t>& descriptors, uint8_t* centre) {
  int counts[kDescriptorBytes * 8] = {0};
  for (int m : members) {
    const uint8_t* d = DescriptorAt(descriptors, m);
    for (int bit = 0; bit < kDescriptorBytes * 8; ++bit) {
      counts[bit] += (d[bit / 8] >> (bit % 8)) & 1;
    }
  }
  std::memset(centre, 0, kDescriptorBytes);
  const int n = static_cast<int>(members.size());
  for (int bit = 0; bit < kDescriptorBytes * 8; ++bit) {
    if (2 * counts[bit] >= n) centre[bit / 8] |= uint8_t(1u << (bit % 8));
  }
}

// Lloyd iterations from the seeded centres; returns the non-empty clusters.
std::vector<std::vector<int>> Cluster(const std::vector<int>& members,
                                      const std::vector<uint8_t>& descriptors,
                                      std::vector<uint8_t>* centres,
                                      int max_iterations) {
  const int k = static_cast<int>(centres->size() / kDescriptorBytes);
  std::vector<int> assignment(members.size(), -1);
  std::vector<std::vector<int>> clusters;
  for (int it = 0; it < std::max(1, max_iterations); ++it) {
    bool changed = false;
    for (size_t i = 0; i < members.size(); ++i) {
      const int c = Nearest(DescriptorAt(descriptors, members[i]), *centres);
      changed |= c != assignment[i];
      assignment[i] = c;
    }
    if (!changed && it > 0) break;
    clusters.assign(k, {});
    for (size_t i = 0; i < members.size(); ++i) {
      clusters[assignment[i]].push_back(members[i]);
    }
    for (int c = 0; c < k; ++c) {
      if (!clusters[c].empty()) {
        MajorityCentre(clusters[c], descriptors,
                       centres->data() + c * kDescriptorBytes);
      }
    }
  }
  std::vector<std::vector<int>> non_empty;
  std::vector<uint8_t> kept;
  for (int c = 0; c < k; ++c) {
    if (clusters[c].empty()) continue;
    non_empty.push_back(std::move(clusters[c]));
    kept.insert(kept.end(), centres->begin() + c * kDescriptorBytes,
                centres->begin() + (c + 1) * kDescriptorBytes);
  }
  *centres = std::move(kept);
  return non_empty;
}

}  // namespace

bool VocabularyOptions::Check() const {
  return branching >= 2 && branching <= 64 && levels >= 1 && levels <= 8 &&
         max_iterations >= 1;
}

void Vocabulary::Grow(node_t node, int depth, std::vector<int> members,
                      const std::vector<uint8_t>& descriptors,
                      std::mt19937* rng) {
  std::vector<std::vector<int>> clusters;
  std::vector<uint8_t> centres;
  if (static_cast<int>(members.size()) <= branching_) {
    // As DBoW2: each member its own child.
    for (int m : members) {
      clusters.push_back({m});
      const uint8_t* d = DescriptorAt(descriptors, m);
      centres.insert(centres.end(), d, d + kDescriptorBytes);
    }
  } else {
    centres = SeedCentres(members, descriptors, branching_, rng);
    clusters = Cluster(members, descriptors, &centres, max_iterations_);
  }
  const uint32_t first = static_cast<uint32_t>(nodes_.size());
  nodes_[node].first_child = first;
  nodes_[node].num_children = static_cast<uint32_t>(clusters.size());
  for (size_t c = 0; c < clusters.size(); ++c) {
    Node child;
    std::copy_n(centres.begin() + c * kDescriptorBytes, kDescriptorBytes,
                child.centre.begin());
    nodes_.push_back(child);
  }
  if (depth + 1 >= levels_) return;
  for (size_t c = 0; c < clusters.size(); ++c) {
    if (clusters[c].size() > 1) {
      Grow(first + c, depth + 1, std::move(clusters[c]), descriptors, rng);
    }
  }
}

Vocabulary Vocabulary::Train(const std::vector<uint8_t>& descriptors,
                             const std::vector<int>& image_of, int num_images,
                             const VocabularyOptions& options) {
  if (!options.Check()) throw std::invalid_argument("bad vocabulary options");
  const size_t n = descriptors.size() / kDescriptorBytes;
  if (n == 0 || descriptors.size() % kDescriptorBytes != 0 ||
      image_of.size() != n || num_images <= 0) {
    throw std::invalid_argument("no or inconsistent training descriptors");
  }
  Vocabulary vocabulary;
  vocabulary.branching_ = options.branching;
  vocabulary.levels_ = options.levels;
  vocabulary.max_iterations_ = options.max_iterations;
  vocabulary.nodes_.emplace_back();
  std::vector<int> all(n);
  for (size_t i = 0; i < n; ++i) all[i] = static_cast<int>(i);
  std::mt19937 rng(options.seed);
  vocabulary.Grow(0, 0, std::move(all), descriptors, &rng);

  // Words are the leaves in node order.
  int num_words = 0;
  for (Node& node : vocabulary.nodes_) {
    if (node.num_children == 0) node.word = num_words++;
  }
  // Inverse document frequency over the training images, from the words the
  // trained tree gives the training descriptors.
  std::vector<int> last_image(num_words, -1), images_with(num_words, 0);
  std::vector<std::pair<int, word_t>> image_word;
  image_word.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    image_word.emplace_back(image_of[i],
                            vocabulary.WordOf(DescriptorAt(descriptors, i)));
  }
  std::sort(image_word.begin(), image_word.end());
  for (const auto& [image, word] : image_word) {
    if (last_image[word] != image) {
      last_image[word] = image;
      ++images_with[word];
    }
  }
  vocabulary.word_weights_.resize(num_words);
  for (int w = 0; w < num_words; ++w) {
    vocabulary.word_weights_[w] = static_cast<float>(
        std::log(static_cast<double>(num_images) / std::max(1, images_with[w])));
  }
  return vocabulary;
}

node_t Vocabulary::Descend(const uint8_t* descriptor, int depth,
                           node_t* at_depth) const {
  node_t node = 0;
  int level = 0;
  if (at_depth != nullptr) *at_depth = 0;
  while (nodes_[node].num_children > 0) {
    const Node& parent = nodes_[node];
    node_t best = parent.first_child;
    int best_distance = 1 << 30;
    for (uint32_t c = 0; c < parent.num_children; ++c) {
      const node_t child = parent.first_child + c;
      const int d = HammingDistance(descriptor, nodes_[child].centre.data());
      if (d < best_distance) {
        best_distance = d;
        best = child;
      }
    }
    node = best;
    ++level;
    if (at_depth != nullptr && level <= depth) *at_depth = node;
  }
  return node;
}

word_t Vocabulary::WordOf(const uint8_t* descriptor) const {
  return static_cast<word_t>(nodes_[Descend(descriptor, 0, nullptr)].word);
}

void Vocabulary::Transform(const uint8_t* descriptors, size_t num,
                           int levels_up, BowVector* bow,
                           FeatureVector* features) const {
  const int depth = std::max(1, levels_ - levels_up);
  std::vector<word_t> words(num);
  std::vector<std::pair<node_t, int>> node_of;
  if (features != nullptr) node_of.reserve(num);
  for (size_t i = 0; i < num; ++i) {
    node_t node = 0;
    const node_t leaf = Descend(descriptors + i * kDescriptorBytes, depth,
                                features != nullptr ? &node : nullptr);
    words[i] = static_cast<word_t>(nodes_[leaf].word);
    if (features != nullptr) node_of.emplace_back(node, static_cast<int>(i));
  }
  std::sort(words.begin(), words.end());
  bow->entries.clear();
  double sum = 0;
  for (size_t i = 0; i < words.size();) {
    size_t j = i;
    while (j < words.size() && words[j] == words[i]) ++j;
    const double weight = (j - i) * static_cast<double>(word_weights_[words[i]]);
    if (weight > 0) {
      bow->entries.emplace_back(words[i], static_cast<float>(weight));
      sum += weight;
    }
    i = j;
  }
  if (sum > 0) {
    for (auto& entry : bow->entries) entry.second = static_cast<float>(entry.second / sum);
  }
  if (features == nullptr) return;
  std::sort(node_of.begin(), node_of.end());
  features->entries.clear();
  for (const auto& [node, index] : node_of) {
    if (features->entries.empty() || features->entries.back().first != node) {
      features->entries.emplace_back(node, std::vector<int>{});
    }
    features->entries.back().second.push_back(index);
  }
}

std::vector<uint8_t> Vocabulary::ToBytes() const {
  std::vector<uint8_t> out(std::begin(kMagic), std::end(kMagic));
  PutU32(branching_, &out);
  PutU32(levels_, &out);
  PutU32(static_cast<uint32_t>(nodes_.size()), &out);
  PutU32(static_cast<uint32_t>(word_weights_.size()), &out);
  for (const Node& node : nodes_) {
    PutU32(node.first_child, &out);
    PutU32(node.num_children, &out);
    PutU32(static_cast<uint32_t>(node.word), &out);
    out.insert(out.end(), node.centre.begin(), node.centre.end());
  }
  for (float weight : word_weights_) {
    uint32_t bits;
    std::memcpy(&bits, &weight, sizeof(bits));
    PutU32(bits, &out);
  }
  PutU64(Fnv1a(out.data(), out.size()), &out);
  return out;
}

Vocabulary Vocabulary::FromBytes(const uint8_t* data, size_t size,
                                 const std::string& name) {
  Reader reader(data, size, name);
  uint8_t magic[sizeof(kMagic)];
  reader.Bytes(magic, sizeof(magic));
  if (std::memcmp(magic, kMagic, sizeof(kMagic)) != 0) {
    reader.Fail("not a slamdb vocabulary file (bad magic)");
  }
  Vocabulary v;
  v.branching_ = static_cast<int>(reader.U32());
  v.levels_ = static_cast<int>(reader.U32());
  const uint32_t num_nodes = reader.U32();
  const uint32_t num_words = reader.U32();
  if (v.branching_ < 2 || v.branching_ > 64 || v.levels_ < 1 || v.levels_ > 8 ||
      num_nodes == 0 || num_words == 0 || num_words > num_nodes ||
      (size - reader.pos()) / kNodeBytes < num_nodes) {
    reader.Fail("bad vocabulary header");
  }
  v.nodes_.resize(num_nodes);
  uint32_t leaves = 0;
  for (uint32_t i = 0; i < num_nodes; ++i) {
    Node& node = v.nodes_[i];
    node.first_child = reader.U32();
    node.num_children = reader.U32();
    node.word = static_cast<int32_t>(reader.U32());
    reader.Bytes(node.centre.data(), kDescriptorBytes);
    const bool leaf = node.num_children == 0;
    // Children come after their parent, inside the node array; a leaf has
    // the next word id.
    if ((leaf && node.word != static_cast<int32_t>(leaves)) ||
        (!leaf && (node.word != -1 || node.first_child <= i ||
                   node.num_children > static_cast<uint32_t>(v.branching_) ||
                   node.first_child + node.num_children > num_nodes))) {
      reader.Fail("corrupt vocabulary tree (node " + std::to_string(i) + ")");
    }
    leaves += leaf ? 1 : 0;
  }
  if (leaves != num_words) reader.Fail("corrupt vocabulary tree (word count)");
  v.word_weights_.resize(num_words);
  for (float& weight : v.word_weights_) {
    const uint32_t bits = reader.U32();
    std::memcpy(&weight, &bits, sizeof(weight));
    if (!std::isfinite(weight) || weight < 0) reader.Fail("bad word weight");
  }
  const size_t hashed = reader.pos();
  uint8_t stored[8];
  reader.Bytes(stored, sizeof(stored));
  uint64_t hash = 0;
  for (int b = 0; b < 8; ++b) hash |= uint64_t{stored[b]} << (8 * b);
  if (hash != Fnv1a(data, hashed)) reader.Fail("checksum mismatch (corrupt file)");
  if (reader.pos() != size) reader.Fail("trailing bytes after the vocabulary");
  v.max_iterations_ = 0;
  return v;
}

Vocabulary Vocabulary::Load(const std::string& path) {
  const std::string bytes = ReadFileToString(path);
  return FromBytes(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(),
                   path);
}

void Vocabulary::Save(const std::string& path) const {
  const std::vector<uint8_t> bytes = ToBytes();
  WriteFileAtomically(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace slamdb
