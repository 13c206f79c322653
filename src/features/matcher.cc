#include "features/matcher.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "util/check.h"

namespace slamdb {
namespace {

constexpr int kNoDistance = std::numeric_limits<int>::max();

// Number of descriptors in a blob; throws unless it is whole.
size_t NumDescriptors(const std::vector<uint8_t>& descriptors) {
  THROW_CHECK_EQ(descriptors.size() % kDescriptorBytes, 0u);
  return descriptors.size() / kDescriptorBytes;
}

// Best and second best distance (and who gave the best) over candidates.
struct BestTwo {
  int best = kNoDistance;
  int second = kNoDistance;
  int best_index = -1;
  int best_octave = -1;
  int second_octave = -1;

  void Offer(int distance, int index, int octave) {
    if (distance < best) {
      second = best;
      second_octave = best_octave;
      best = distance;
      best_index = index;
      best_octave = octave;
    } else if (distance < second) {
      second = distance;
      second_octave = octave;
    }
  }
};

// best < ratio * second, with an absent second best always passing.
bool PassesRatio(int best, int second, double ratio) {
  if (second == kNoDistance) return true;
  return static_cast<double>(best) < ratio * second;
}

}  // namespace

// The baseline x86-64 target has no popcount instruction and the software
// fallback is five times slower; build a popcnt clone picked at load time.
// Not under ThreadSanitizer: the clones' ifunc resolver runs during
// relocation, before the TSan runtime is up, and crashes the program.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__POPCNT__) && \
    defined(__linux__) && !defined(__SANITIZE_THREAD__)
#define SLAMDB_POPCOUNT_CLONES __attribute__((target_clones("popcnt", "default")))
#else
#define SLAMDB_POPCOUNT_CLONES
#endif

SLAMDB_POPCOUNT_CLONES
int HammingDistance(const uint8_t* a, const uint8_t* b) {
  static_assert(kDescriptorBytes % sizeof(uint64_t) == 0,
                "descriptor must be whole 64-bit words");
  int distance = 0;
  for (int w = 0; w < kDescriptorBytes; w += sizeof(uint64_t)) {
    uint64_t x, y;
    std::memcpy(&x, a + w, sizeof(x));
    std::memcpy(&y, b + w, sizeof(y));
    distance += __builtin_popcountll(x ^ y);
  }
  return distance;
}

std::vector<bool> RotationConsistencyMask(const std::vector<float>& rotation_deg,
                                          int num_bins) {
  THROW_CHECK_GE(num_bins, 1);
  const int n = static_cast<int>(rotation_deg.size());
  std::vector<int> bin_of(n, -1);
  std::vector<int> votes(num_bins, 0);
  for (int i = 0; i < n; ++i) {
    const double r = rotation_deg[i];
    if (!std::isfinite(r)) continue;
    double wrapped = std::fmod(r, 360.0);
    if (wrapped < 0) wrapped += 360.0;
    int bin = static_cast<int>(std::floor(wrapped * num_bins / 360.0));
    bin = std::min(std::max(bin, 0), num_bins - 1);
    bin_of[i] = bin;
    ++votes[bin];
  }
  // The three most voted bins, ties to the lower bin.
  int top[3] = {-1, -1, -1};
  for (int b = 0; b < num_bins; ++b) {
    if (votes[b] == 0) continue;
    for (int k = 0; k < 3; ++k) {
      if (top[k] < 0 || votes[b] > votes[top[k]]) {
        for (int j = 2; j > k; --j) top[j] = top[j - 1];
        top[k] = b;
        break;
      }
    }
  }
  std::vector<bool> keep_bin(num_bins, false);
  if (top[0] >= 0) {
    keep_bin[top[0]] = true;
    const double floor_votes = 0.1 * votes[top[0]];
    // As ORB-SLAM: a weak second bin also drops the third.
    if (top[1] >= 0 && votes[top[1]] >= floor_votes) {
      keep_bin[top[1]] = true;
      if (top[2] >= 0 && votes[top[2]] >= floor_votes) keep_bin[top[2]] = true;
    }
  }
  std::vector<bool> mask(n, false);
  for (int i = 0; i < n; ++i) mask[i] = bin_of[i] >= 0 && keep_bin[bin_of[i]];
  return mask;
}

bool InitializationMatchOptions::Check() const {
  return window_radius > 0 && nn_ratio > 0 && nn_ratio <= 1.0 &&
         max_distance >= 0 && histogram_bins >= 1;
}

int SearchForInitialization(const std::vector<Keypoint>& ref_keypoints,
                            const std::vector<uint8_t>& ref_descriptors,
                            const std::vector<Keypoint>& cur_keypoints,
                            const std::vector<uint8_t>& cur_descriptors,
                            const InitializationMatchOptions& options,
                            std::vector<int>* ref_to_cur,
                            const std::vector<Eigen::Vector2d>* window_centers) {
  THROW_CHECK(options.Check());
  THROW_CHECK(ref_to_cur != nullptr);
  THROW_CHECK_EQ(NumDescriptors(ref_descriptors), ref_keypoints.size());
  THROW_CHECK_EQ(NumDescriptors(cur_descriptors), cur_keypoints.size());
  if (window_centers != nullptr) {
    THROW_CHECK_EQ(window_centers->size(), ref_keypoints.size());
  }
  const int num_ref = static_cast<int>(ref_keypoints.size());
  ref_to_cur->assign(num_ref, -1);
  const KeypointGrid grid(cur_keypoints);
  std::vector<int> cur_to_ref(cur_keypoints.size(), -1);
  std::vector<int> cur_distance(cur_keypoints.size(), kNoDistance);
  std::vector<int> candidates;

  for (int i = 0; i < num_ref; ++i) {
    const Keypoint& ref = ref_keypoints[i];
    if (options.max_octave >= 0 && ref.octave > options.max_octave) continue;
    const double cu = window_centers ? (*window_centers)[i].x() : ref.u;
    const double cv = window_centers ? (*window_centers)[i].y() : ref.v;
    const int octave = options.same_octave ? ref.octave : -1;
    const uint8_t* d_ref = DescriptorAt(ref_descriptors, i);
    BestTwo best;
    grid.FeaturesInArea(cu, cv, options.window_radius, octave, octave, &candidates);
    for (int c : candidates) {
      const int d = HammingDistance(d_ref, DescriptorAt(cur_descriptors, c));
      // A current keypoint already holding a closer match is not taken.
      if (cur_distance[c] <= d) continue;
      best.Offer(d, c, cur_keypoints[c].octave);
    }
    if (best.best_index < 0 || best.best > options.max_distance) continue;
    if (!PassesRatio(best.best, best.second, options.nn_ratio)) continue;
    const int c = best.best_index;
    if (cur_to_ref[c] >= 0) (*ref_to_cur)[cur_to_ref[c]] = -1;
    (*ref_to_cur)[i] = c;
    cur_to_ref[c] = i;
    cur_distance[c] = best.best;
  }

  if (options.check_orientation) {
    std::vector<int> matched;
    std::vector<float> rotation;
    for (int i = 0; i < num_ref; ++i) {
      const int c = (*ref_to_cur)[i];
      if (c < 0) continue;
      matched.push_back(i);
      rotation.push_back(ref_keypoints[i].angle_deg -
                         cur_keypoints[c].angle_deg);
    }
    const std::vector<bool> keep =
        RotationConsistencyMask(rotation, options.histogram_bins);
    for (size_t k = 0; k < matched.size(); ++k) {
      if (!keep[k]) (*ref_to_cur)[matched[k]] = -1;
    }
  }
  return static_cast<int>(std::count_if(ref_to_cur->begin(), ref_to_cur->end(),
                                        [](int c) { return c >= 0; }));
}

bool ProjectionMatchOptions::Check() const {
  return radius_factor > 0 && scale_factor >= 1.0 && octaves_below >= 0 &&
         octaves_above >= 0 && nn_ratio > 0 && nn_ratio <= 1.0 &&
         max_distance >= 0 && histogram_bins >= 1;
}

int SearchByProjection(const std::vector<ProjectedPoint>& points,
                       const std::vector<Keypoint>& keypoints,
                       const std::vector<uint8_t>& descriptors,
                       const KeypointGrid& grid,
                       const ProjectionMatchOptions& options,
                       std::vector<int>* point_to_keypoint,
                       const std::vector<bool>* keypoint_available) {
  THROW_CHECK(options.Check());
  THROW_CHECK(point_to_keypoint != nullptr);
  THROW_CHECK_EQ(NumDescriptors(descriptors), keypoints.size());
  THROW_CHECK_EQ(static_cast<size_t>(grid.NumKeypoints()), keypoints.size());
  if (keypoint_available != nullptr) {
    THROW_CHECK_EQ(keypoint_available->size(), keypoints.size());
  }
  const int num_points = static_cast<int>(points.size());
  point_to_keypoint->assign(num_points, -1);
  std::vector<int> distance(num_points, kNoDistance);
  // Per keypoint: the point holding it so far.
  std::vector<int> owner(keypoints.size(), -1);
  std::vector<int> candidates;

  for (int p = 0; p < num_points; ++p) {
    const ProjectedPoint& point = points[p];
    THROW_CHECK_GE(point.octave, 0);
    const double radius = options.radius_factor * point.radius_scale *
                          std::pow(options.scale_factor, point.octave);
    const int min_octave = std::max(0, point.octave - options.octaves_below);
    const int max_octave = point.octave + options.octaves_above;
    BestTwo best;
    grid.FeaturesInArea(point.u, point.v, radius, min_octave, max_octave, &candidates);
    for (int k : candidates) {
      if (keypoint_available && !(*keypoint_available)[k]) continue;
      best.Offer(HammingDistance(point.descriptor.data(),
                                 DescriptorAt(descriptors, k)),
                 k, keypoints[k].octave);
    }
    if (best.best_index < 0 || best.best > options.max_distance) continue;
    if (best.best_octave == best.second_octave &&
        !(best.best <= options.nn_ratio * best.second)) {
      continue;
    }
    const int k = best.best_index;
    const int rival = owner[k];
    if (rival >= 0) {
      // Equal distances leave the keypoint to the lower (earlier) index.
      if (distance[rival] <= best.best) continue;
      (*point_to_keypoint)[rival] = -1;
      distance[rival] = kNoDistance;
    }
    owner[k] = p;
    (*point_to_keypoint)[p] = k;
    distance[p] = best.best;
  }

  if (options.check_orientation) {
    std::vector<int> checked;
    std::vector<float> rotation;
    for (int p = 0; p < num_points; ++p) {
      const int k = (*point_to_keypoint)[p];
      if (k < 0 || points[p].angle_deg < 0) continue;
      checked.push_back(p);
      rotation.push_back(points[p].angle_deg - keypoints[k].angle_deg);
    }
    const std::vector<bool> keep =
        RotationConsistencyMask(rotation, options.histogram_bins);
    for (size_t i = 0; i < checked.size(); ++i) {
      if (!keep[i]) (*point_to_keypoint)[checked[i]] = -1;
    }
  }
  return static_cast<int>(std::count_if(point_to_keypoint->begin(),
                                        point_to_keypoint->end(),
                                        [](int k) { return k >= 0; }));
}

bool DescriptorMatchOptions::Check() const {
  return nn_ratio > 0 && nn_ratio <= 1.0 && max_distance >= 0;
}

std::vector<DescriptorMatch> MatchDescriptors(
    const std::vector<uint8_t>& descriptors_a,
    const std::vector<uint8_t>& descriptors_b,
    const DescriptorMatchOptions& options) {
  THROW_CHECK(options.Check());
  const int num_a = static_cast<int>(NumDescriptors(descriptors_a));
  const int num_b = static_cast<int>(NumDescriptors(descriptors_b));
  std::vector<DescriptorMatch> matches;
  if (num_a == 0 || num_b == 0) return matches;

  // One pass over all pairs: each a's best two, and each b's best a for
  // the mutual check (ties to the lower a).
  std::vector<BestTwo> best_of_a(num_a);
  std::vector<int> best_a_of_b(num_b, -1);
  std::vector<int> best_d_of_b(num_b, kNoDistance);
  for (int a = 0; a < num_a; ++a) {
    const uint8_t* da = DescriptorAt(descriptors_a, a);
    for (int b = 0; b < num_b; ++b) {
      const int d = HammingDistance(da, DescriptorAt(descriptors_b, b));
      best_of_a[a].Offer(d, b, 0);
      if (d < best_d_of_b[b]) {
        best_d_of_b[b] = d;
        best_a_of_b[b] = a;
      }
    }
  }
  // nn_ratio == 1 disables the ratio test (ties included).
  const bool ratio_test = options.nn_ratio < 1.0;
  for (int a = 0; a < num_a; ++a) {
    const BestTwo& best = best_of_a[a];
    if (best.best > options.max_distance) continue;
    if (ratio_test && !PassesRatio(best.best, best.second, options.nn_ratio)) {
      continue;
    }
    if (options.mutual && best_a_of_b[best.best_index] != a) continue;
    matches.push_back({a, best.best_index, best.best});
  }
  return matches;
}

int MedianDescriptorIndex(const std::vector<uint8_t>& descriptors) {
  const int n = static_cast<int>(NumDescriptors(descriptors));
  if (n == 0) return -1;
  int best_index = 0;
  int best_median = kNoDistance;
  std::vector<int> row(n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      row[j] = HammingDistance(DescriptorAt(descriptors, i),
                               DescriptorAt(descriptors, j));
    }
    const int mid = (n - 1) / 2;
    std::nth_element(row.begin(), row.begin() + mid, row.end());
    if (row[mid] < best_median) {
      best_median = row[mid];
      best_index = i;
    }
  }
  return best_index;
}

}  // namespace slamdb
