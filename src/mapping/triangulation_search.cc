#include "mapping/triangulation_search.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "util/check.h"

namespace slamdb {
namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

// The unmatched keypoints of the second keyframe as flat arrays, so that the
// epipolar test over all of them is one tight loop.
struct Candidates {
  std::vector<int> index;
  std::vector<double> u, v;
  std::vector<double> line_threshold;     // epipolar_chi2 * sigma^2.
  std::vector<double> epipole_threshold;  // epipole_min_distance2 * scale.
};

// Points binned into strips along one coordinate, each strip sorted by the
// other: the points near a line whose slope (d across / d along) is at most
// 1 in magnitude are found strip by strip with a binary search.
class StripIndex {
 public:
  StripIndex(const std::vector<double>& along,
             const std::vector<double>& across, double width)
      : width_(width) {
    if (along.empty()) return;
    origin_ = *std::min_element(along.begin(), along.end());
    const double end = *std::max_element(along.begin(), along.end());
    strips_.resize(static_cast<size_t>((end - origin_) / width_) + 1);
    for (size_t j = 0; j < along.size(); ++j) {
      strips_[static_cast<size_t>((along[j] - origin_) / width_)].push_back(
          {across[j], static_cast<int>(j)});
    }
    for (auto& strip : strips_) std::sort(strip.begin(), strip.end());
  }

  // Calls visit(j) for every point j whose `across` lies within `margin` of
  // slope * along + intercept (and maybe a few more), once each, among the
  // strips that reach [along_lo, along_hi].
  template <typename Visit>
  void ForEachNearLine(double slope, double intercept, double margin,
                       double along_lo, double along_hi, Visit visit) const {
    if (strips_.empty() || along_hi < origin_) return;
    const double n = static_cast<double>(strips_.size());
    const double lo_k = (along_lo - origin_) / width_;
    const double hi_k = (along_hi - origin_) / width_;
    if (lo_k >= n) return;
    const size_t first = lo_k <= 0 ? 0 : static_cast<size_t>(lo_k);
    const size_t last =
        hi_k >= n - 1 ? strips_.size() - 1 : static_cast<size_t>(hi_k);
    for (size_t k = first; k <= last; ++k) {
      const auto& strip = strips_[k];
      if (strip.empty()) continue;
      const double lo_along = origin_ + width_ * static_cast<double>(k);
      const double a0 = slope * lo_along + intercept;
      const double a1 = slope * (lo_along + width_) + intercept;
      const double lo = std::min(a0, a1) - margin;
      const double hi = std::max(a0, a1) + margin;
      auto it = std::lower_bound(strip.begin(), strip.end(),
                                 std::make_pair(lo, -1));
      for (; it != strip.end() && it->first <= hi; ++it) visit(it->second);
    }
  }

 private:
  double width_;
  double origin_ = 0;
  std::vector<std::vector<std::pair<double, int>>> strips_;
};

// Whether keypoint i of kf observes a map point (empty point_ids: none does).
bool IsMatched(const Keyframe& kf, size_t i) {
  return !kf.point_ids.empty() && kf.point_ids[i] != kInvalidPoint3dId;
}

Candidates UnmatchedKeypoints(const Keyframe& kf, const MappingContext& context,
                              const TriangulationSearchOptions& options) {
  Candidates c;
  const std::vector<Keypoint>& kps = kf.keypoints();
  for (size_t i = 0; i < kps.size(); ++i) {
    if (IsMatched(kf, i)) continue;
    c.index.push_back(static_cast<int>(i));
    c.u.push_back(kps[i].u);
    c.v.push_back(kps[i].v);
    c.line_threshold.push_back(options.epipolar_chi2 *
                               context.Sigma2Of(kps[i].octave));
    c.epipole_threshold.push_back(options.epipole_min_distance2 *
                                  context.ScaleOf(kps[i].octave));
  }
  return c;
}

}  // namespace

bool TriangulationSearchOptions::Check() const {
  return max_distance >= 0 && nn_ratio > 0 && nn_ratio <= 1 &&
         epipolar_chi2 > 0 && epipole_min_distance2 >= 0 &&
         histogram_bins >= 1 && max_disparity_px >= 0 && min_depth >= 0;
}

Eigen::Matrix3d FundamentalFromPoses(const Rigid3d& cam1_from_world,
                                     const Rigid3d& cam2_from_world,
                                     const Eigen::Matrix3d& K) {
  return FundamentalFromRelativePose(
      cam2_from_world * cam1_from_world.Inverse(), K);
}

Eigen::Matrix3d FundamentalFromRelativePose(const Rigid3d& cam2_from_cam1,
                                            const Eigen::Matrix3d& K) {
  const Eigen::Matrix3d E = Skew(cam2_from_cam1.translation) *
                            cam2_from_cam1.rotation.toRotationMatrix();
  const Eigen::Matrix3d K_inv = K.inverse();
  return K_inv.transpose() * E * K_inv;
}

std::vector<KeypointPair> SearchForTriangulation(
    const Keyframe& kf1, const Keyframe& kf2, const MappingContext& context,
    const TriangulationSearchOptions& options) {
  THROW_CHECK(options.Check());
  THROW_CHECK(kf1.point_ids.empty() ||
              kf1.point_ids.size() == kf1.keypoints().size());
  THROW_CHECK(kf2.point_ids.empty() ||
              kf2.point_ids.size() == kf2.keypoints().size());
  const Rigid3d cam2_from_cam1 = kf2.cam_from_world * kf1.cam_from_world.Inverse();
  const Eigen::Matrix3d F21 = FundamentalFromRelativePose(cam2_from_cam1, context.K);
  const Eigen::Matrix3d R21 = cam2_from_cam1.rotation.toRotationMatrix();
  const Eigen::Matrix3d K_inv = context.K.inverse();
  // The epipole in view 2: where kf1's center projects.
  const Eigen::Vector3d c1_in_2 = kf2.cam_from_world * kf1.Center();
  const bool has_epipole = c1_in_2.z() > 0;
  Eigen::Vector3d epipole = context.K * c1_in_2;
  if (has_epipole) epipole /= epipole.z();

  const Candidates cand = UnmatchedKeypoints(kf2, context, options);
  const std::vector<Keypoint>& kps1 = kf1.keypoints();
  constexpr int kNone = std::numeric_limits<int>::max();

  // Candidates near a line are found in strips: along u for lines closer to
  // horizontal, along v for steeper ones. The exact test follows, so the
  // result is that of testing every candidate.
  constexpr double kStripWidth = 32.0;
  const StripIndex by_u(cand.u, cand.v, kStripWidth);
  const StripIndex by_v(cand.v, cand.u, kStripWidth);
  double max_line_threshold = 0;
  for (double t : cand.line_threshold) {
    max_line_threshold = std::max(max_line_threshold, t);
  }
  const double max_band = std::sqrt(max_line_threshold) + 1e-6;
  const bool window = options.max_disparity_px > 0;
  const double max_disparity2 = options.max_disparity_px * options.max_disparity_px;
  constexpr double kUnbounded = std::numeric_limits<double>::infinity();

  // Best candidate of every unmatched keypoint of kf1.
  std::vector<KeypointPair> best_of_1;
  for (size_t i1 = 0; i1 < kps1.size(); ++i1) {
    if (IsMatched(kf1, i1)) continue;
    const Eigen::Vector3d line = F21 * Eigen::Vector3d(kps1[i1].u, kps1[i1].v, 1);
    const double a = line.x(), b = line.y(), c = line.z();
    const double den = a * a + b * b;
    if (!(den > 0)) continue;
    const uint8_t* d1 = kf1.DescriptorOf(static_cast<int>(i1));
    int best = kNone, second = kNone, best_j = -1;
    const double u1 = kps1[i1].u, v1 = kps1[i1].v;
    // The depth segment: from x_far (infinity) to x_near (min_depth).
    bool segment = false;
    Eigen::Vector2d x_far, dir;
    double length = 0;
    if (options.min_depth > 0) {
      const Eigen::Vector3d ray = R21 * (K_inv * Eigen::Vector3d(u1, v1, 1));
      const Eigen::Vector3d near = ray * options.min_depth + cam2_from_cam1.translation;
      if (ray.z() > 0 && near.z() > 0) {
        segment = true;
        x_far = (context.K * ray).hnormalized();
        dir = (context.K * near).hnormalized() - x_far;
        length = dir.norm();
        if (length > 0) dir /= length;
      }
    }
    // The tests are filters, so their order changes no result: the epipolar
    // band first, which most strip neighbours fail (a strip holds a band of
    // the coarsest octave's width, and more where the line is steep).
    auto visit = [&](int j) {
      const double num = a * cand.u[j] + b * cand.v[j] + c;
      if (!(num * num < cand.line_threshold[j] * den)) return;
      if (window) {
        const double du = cand.u[j] - u1, dv = cand.v[j] - v1;
        if (du * du + dv * dv > max_disparity2) return;
      }
      if (segment) {
        const double s = (cand.u[j] - x_far.x()) * dir.x() +
                         (cand.v[j] - x_far.y()) * dir.y();
        if (s < -max_band || s > length + max_band) return;
      }
      if (has_epipole) {
        const double ex = epipole.x() - cand.u[j], ey = epipole.y() - cand.v[j];
        if (ex * ex + ey * ey < cand.epipole_threshold[j]) return;
      }
      const int dist = HammingDistance(d1, kf2.DescriptorOf(cand.index[j]));
      // Ties go to the lower candidate, whatever the visiting order.
      if (dist < best || (dist == best && j < best_j)) {
        second = best;
        best = dist;
        best_j = j;
      } else if (dist < second) {
        second = dist;
      }
    };
    // |across - line(along)| = distance * sqrt(1 + slope^2).
    // The along range: the window around the keypoint, cut to the segment.
    const double r = window ? options.max_disparity_px : kUnbounded;
    auto along_range = [&](int axis, double at) {
      double lo = at - r, hi = at + r;
      if (segment) {
        const double end = x_far[axis] + dir[axis] * length;
        lo = std::max(lo, std::min(x_far[axis], end) - max_band);
        hi = std::min(hi, std::max(x_far[axis], end) + max_band);
      }
      return std::make_pair(lo, hi);
    };
    if (std::abs(b) >= std::abs(a)) {
      const double slope = -a / b;
      const auto [lo, hi] = along_range(0, u1);
      if (lo <= hi) {
        by_u.ForEachNearLine(slope, -c / b, max_band * std::sqrt(1 + slope * slope),
                             lo, hi, visit);
      }
    } else {
      const double slope = -b / a;
      const auto [lo, hi] = along_range(1, v1);
      if (lo <= hi) {
        by_v.ForEachNearLine(slope, -c / a, max_band * std::sqrt(1 + slope * slope),
                             lo, hi, visit);
      }
    }
    if (best_j < 0 || best > options.max_distance) continue;
    if (second != kNone && options.nn_ratio < 1 &&
        !(best < options.nn_ratio * second)) {
      continue;
    }
    best_of_1.push_back({static_cast<int>(i1), cand.index[best_j], best});
  }

  // One pair per keypoint of kf2: the closest descriptor, then lower idx1.
  std::vector<int> owner(kf2.keypoints().size(), -1);
  for (size_t k = 0; k < best_of_1.size(); ++k) {
    int& o = owner[best_of_1[k].idx2];
    if (o < 0 || best_of_1[k].distance < best_of_1[o].distance) {
      o = static_cast<int>(k);
    }
  }
  std::vector<KeypointPair> pairs;
  for (size_t k = 0; k < best_of_1.size(); ++k) {
    if (owner[best_of_1[k].idx2] == static_cast<int>(k)) {
      pairs.push_back(best_of_1[k]);
    }
  }

  if (options.check_orientation && !pairs.empty()) {
    std::vector<float> rotation(pairs.size());
    for (size_t k = 0; k < pairs.size(); ++k) {
      rotation[k] = kps1[pairs[k].idx1].angle_deg -
                    kf2.keypoints()[pairs[k].idx2].angle_deg;
    }
    const std::vector<bool> keep =
        RotationConsistencyMask(rotation, options.histogram_bins);
    std::vector<KeypointPair> kept;
    for (size_t k = 0; k < pairs.size(); ++k) {
      if (keep[k]) kept.push_back(pairs[k]);
    }
    pairs.swap(kept);
  }
  return pairs;  // best_of_1 was built in idx1 order.
}

}  // namespace slamdb
