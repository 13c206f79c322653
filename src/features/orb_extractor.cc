#include "features/orb_extractor.h"

#include <algorithm>
#include <cmath>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "features/orb_pattern.h"
#include "util/check.h"

namespace slamdb {
namespace {

// cv::FAST tests a circle of radius 3 and reports no corner within 3 pixels
// of the image it is given.
constexpr int kFastRadius = 3;

// Side of the Gaussian kernel (and its sigma) smoothing a level before the
// binary tests, as ORB and ORB-SLAM do.
constexpr int kBlurKernel = 7;
constexpr double kBlurSigma = 2.0;

// The level smoothed for the binary tests. As OpenCV's ORB does it: the
// level is padded by reflection and the blur runs in place on the unpadded
// view, which (unlike blurring the bare image, a different code path in
// OpenCV 4) makes the descriptors bit-identical to cv::ORB's.
cv::Mat SmoothLevel(const cv::Mat& level) {
  constexpr int kPad = kBlurKernel / 2;
  cv::Mat padded;
  cv::copyMakeBorder(level, padded, kPad, kPad, kPad, kPad,
                     cv::BORDER_REFLECT_101);
  cv::Mat smoothed = padded(cv::Rect(kPad, kPad, level.cols, level.rows));
  cv::GaussianBlur(smoothed, smoothed, cv::Size(kBlurKernel, kBlurKernel),
                   kBlurSigma, kBlurSigma, cv::BORDER_REFLECT_101);
  return smoothed;
}

// A FAST corner of one level, in level pixels.
struct Corner {
  int x = 0;
  int y = 0;
  float response = 0;
};

// True when corner a should be kept over corner b: the stronger one, ties
// broken by position so that the choice never depends on container order.
bool Stronger(const Corner& a, const Corner& b) {
  if (a.response != b.response) return a.response > b.response;
  if (a.y != b.y) return a.y < b.y;
  return a.x < b.x;
}

// Runs FAST over the cells of the region [x0, x1) x [y0, y1) of `level`,
// retrying a cell with the low threshold when the high one found nothing.
// Returns corners inside the region; cells do not overlap, so no corner is
// reported twice.
std::vector<Corner> DetectInCells(const cv::Mat& level, int x0, int y0, int x1,
                                  int y1, const OrbOptions& options) {
  std::vector<Corner> corners;
  const int width = x1 - x0;
  const int height = y1 - y0;
  if (width <= 0 || height <= 0) return corners;
  const int num_cols =
      std::max(1, static_cast<int>(std::lround(
                      static_cast<double>(width) / options.cell_size)));
  const int num_rows =
      std::max(1, static_cast<int>(std::lround(
                      static_cast<double>(height) / options.cell_size)));
  const int cell_w = (width + num_cols - 1) / num_cols;
  const int cell_h = (height + num_rows - 1) / num_rows;
  std::vector<cv::KeyPoint> found;
  for (int row = 0; row < num_rows; ++row) {
    const int cy0 = y0 + row * cell_h;
    const int cy1 = std::min(cy0 + cell_h, y1);
    if (cy1 <= cy0) continue;
    for (int col = 0; col < num_cols; ++col) {
      const int cx0 = x0 + col * cell_w;
      const int cx1 = std::min(cx0 + cell_w, x1);
      if (cx1 <= cx0) continue;
      // The sub-image extends kFastRadius beyond the cell so that FAST can
      // report corners on every pixel of the cell and none outside it.
      const cv::Rect roi(cx0 - kFastRadius, cy0 - kFastRadius,
                         cx1 - cx0 + 2 * kFastRadius,
                         cy1 - cy0 + 2 * kFastRadius);
      const cv::Mat cell = level(roi);
      found.clear();
      cv::FAST(cell, found, options.fast_threshold, true);
      if (found.empty()) {
        cv::FAST(cell, found, options.min_fast_threshold, true);
      }
      for (const cv::KeyPoint& k : found) {
        Corner c;
        c.x = static_cast<int>(std::lround(k.pt.x)) + roi.x;
        c.y = static_cast<int>(std::lround(k.pt.y)) + roi.y;
        c.response = k.response;
        if (c.x >= cx0 && c.x < cx1 && c.y >= cy0 && c.y < cy1) {
          corners.push_back(c);
        }
      }
    }
  }
  return corners;
}

// An axis-aligned node of the distribution quadtree and the corners in it.
struct QuadNode {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  std::vector<int> members;  // Indices into the corner list.

  bool CanSplit() const {
    return members.size() > 1 && (x1 - x0 > 1.0 || y1 - y0 > 1.0);
  }
};

// Splits a node into its (up to four) non-empty quadrants.
void SplitNode(const QuadNode& node, const std::vector<Corner>& corners,
               std::vector<QuadNode>* children) {
  const double xm = 0.5 * (node.x0 + node.x1);
  const double ym = 0.5 * (node.y0 + node.y1);
  QuadNode quad[4];
  for (int q = 0; q < 4; ++q) {
    quad[q].x0 = (q & 1) ? xm : node.x0;
    quad[q].x1 = (q & 1) ? node.x1 : xm;
    quad[q].y0 = (q & 2) ? ym : node.y0;
    quad[q].y1 = (q & 2) ? node.y1 : ym;
  }
  for (int i : node.members) {
    const int q = (corners[i].x >= xm ? 1 : 0) + (corners[i].y >= ym ? 2 : 0);
    quad[q].members.push_back(i);
  }
  for (QuadNode& q : quad) {
    if (!q.members.empty()) children->push_back(std::move(q));
  }
}

// Spreads corners over the region [x0, x1) x [y0, y1): splits quadtree nodes
// (most populated first) until there are at least `target` nodes or none can
// be split, keeps the strongest corner of each node and, if that leaves more
// than `target`, the `target` strongest of those. As ORB-SLAM's
// DistributeOctTree, the initial nodes are about square vertical strips.
std::vector<Corner> DistributeQuadtree(const std::vector<Corner>& corners,
                                       int x0, int y0, int x1, int y1,
                                       int target) {
  std::vector<Corner> kept;
  if (corners.empty() || target <= 0) return kept;
  const double width = x1 - x0;
  const double height = y1 - y0;
  const int num_strips =
      std::max(1, static_cast<int>(std::lround(width / height)));
  const double strip_w = width / num_strips;
  std::vector<QuadNode> nodes(num_strips);
  for (int s = 0; s < num_strips; ++s) {
    nodes[s].x0 = x0 + s * strip_w;
    nodes[s].x1 = s + 1 == num_strips ? x1 : x0 + (s + 1) * strip_w;
    nodes[s].y0 = y0;
    nodes[s].y1 = y1;
  }
  for (int i = 0; i < static_cast<int>(corners.size()); ++i) {
    int s = static_cast<int>((corners[i].x - x0) / strip_w);
    s = std::min(std::max(s, 0), num_strips - 1);
    nodes[s].members.push_back(i);
  }
  nodes.erase(std::remove_if(nodes.begin(), nodes.end(),
                             [](const QuadNode& n) { return n.members.empty(); }),
              nodes.end());

  while (static_cast<int>(nodes.size()) < target) {
    std::vector<int> order;
    for (int i = 0; i < static_cast<int>(nodes.size()); ++i) {
      if (nodes[i].CanSplit()) order.push_back(i);
    }
    if (order.empty()) break;
    std::stable_sort(order.begin(), order.end(), [&nodes](int a, int b) {
      return nodes[a].members.size() > nodes[b].members.size();
    });
    std::vector<bool> was_split(nodes.size(), false);
    std::vector<QuadNode> children;
    int count = static_cast<int>(nodes.size());
    for (int i : order) {
      if (count >= target) break;
      const size_t before = children.size();
      SplitNode(nodes[i], corners, &children);
      count += static_cast<int>(children.size() - before) - 1;
      was_split[i] = true;
    }
    std::vector<QuadNode> next;
    next.reserve(count);
    for (size_t i = 0; i < nodes.size(); ++i) {
      if (!was_split[i]) next.push_back(std::move(nodes[i]));
    }
    for (QuadNode& c : children) next.push_back(std::move(c));
    nodes = std::move(next);
  }

  kept.reserve(nodes.size());
  for (const QuadNode& node : nodes) {
    int best = node.members.front();
    for (int i : node.members) {
      if (Stronger(corners[i], corners[best])) best = i;
    }
    kept.push_back(corners[best]);
  }
  if (static_cast<int>(kept.size()) > target) {
    std::stable_sort(kept.begin(), kept.end(), Stronger);
    kept.resize(target);
  }
  // Row-major order: independent of how the tree was split.
  std::sort(kept.begin(), kept.end(), [](const Corner& a, const Corner& b) {
    return a.y != b.y ? a.y < b.y : a.x < b.x;
  });
  return kept;
}

}  // namespace

bool OrbOptions::Check() const {
  return num_features > 0 && num_levels >= 1 && scale_factor > 1.0 &&
         fast_threshold > 0 && min_fast_threshold > 0 &&
         min_fast_threshold <= fast_threshold &&
         edge_threshold >= kMinEdgeThreshold && cell_size >= 8;
}

std::vector<double> PyramidScaleFactors(int num_levels, double scale_factor) {
  THROW_CHECK_GE(num_levels, 1);
  std::vector<double> scales(num_levels, 1.0);
  for (int l = 1; l < num_levels; ++l) {
    scales[l] = scales[l - 1] * scale_factor;
  }
  return scales;
}

std::vector<int> CircularPatchHalfWidths(int radius) {
  THROW_CHECK_GE(radius, 1);
  // Rows below 45 degrees come from the circle equation; the rows above are
  // filled by mirroring about the diagonal, so that the patch is exactly
  // symmetric (rotating it by 90 degrees gives the same pixel set).
  std::vector<int> umax(radius + 1, 0);
  const double r2 = static_cast<double>(radius) * radius;
  const int v_low =
      static_cast<int>(std::floor(radius * std::sqrt(2.0) / 2 + 1));
  const int v_high = static_cast<int>(std::ceil(radius * std::sqrt(2.0) / 2));
  for (int v = 0; v <= std::min(v_low, radius); ++v) {
    umax[v] = static_cast<int>(std::lround(std::sqrt(r2 - v * v)));
  }
  // Upper rows mirror the lower ones about the diagonal: walking up from
  // the top row, each takes the index of the next lower row at which the
  // half width steps down.
  for (int v = radius, v0 = 0; v >= v_high; --v) {
    while (umax[v0] == umax[v0 + 1]) ++v0;
    umax[v] = v0;
    ++v0;
  }
  return umax;
}

float IntensityCentroidAngle(const cv::Mat& level, int x, int y,
                             const std::vector<int>& umax) {
  const int radius = static_cast<int>(umax.size()) - 1;
  const int step = static_cast<int>(level.step1());
  const uint8_t* center = level.ptr<uint8_t>(y) + x;
  int64_t m10 = 0;
  int64_t m01 = 0;
  for (int u = -radius; u <= radius; ++u) m10 += u * center[u];
  for (int v = 1; v <= radius; ++v) {
    const int d = umax[v];
    int64_t row_diff = 0;
    for (int u = -d; u <= d; ++u) {
      const int below = center[u + v * step];
      const int above = center[u - v * step];
      row_diff += below - above;
      m10 += u * (below + above);
    }
    m01 += v * row_diff;
  }
  double angle =
      std::atan2(static_cast<double>(m01), static_cast<double>(m10)) * 180.0 /
      CV_PI;
  if (angle < 0) angle += 360.0;
  float result = static_cast<float>(angle);
  if (result >= 360.f) result = 0.f;
  return result;
}

void ComputeOrbDescriptor(const cv::Mat& smoothed, int x, int y,
                          float angle_deg, uint8_t* descriptor) {
  // Float arithmetic and rounding as in OpenCV's ORB, so that the same
  // keypoint gives the same bits as cv::ORB::compute.
  const float angle = angle_deg * static_cast<float>(CV_PI / 180.0);
  const float a = std::cos(angle);
  const float b = std::sin(angle);
  const int step = static_cast<int>(smoothed.step);
  const uint8_t* center = smoothed.ptr<uint8_t>(y) + x;
  // Offsets of all 512 rotated sample points first (a loop the compiler
  // can vectorize), then the 256 comparisons.
  constexpr int kSamples = 2 * internal::kOrbPatternTests;
  const int8_t* pattern = &internal::kOrbPattern31[0][0];
  int offset[kSamples];
  for (int i = 0; i < kSamples; ++i) {
    const float px = pattern[2 * i];
    const float py = pattern[2 * i + 1];
    offset[i] = cvRound(px * b + py * a) * step + cvRound(px * a - py * b);
  }
  for (int byte = 0; byte < kDescriptorBytes; ++byte) {
    const int* o = offset + 16 * byte;
    unsigned value = 0;
    for (int bit = 0; bit < 8; ++bit) {
      const bool set = center[o[2 * bit]] < center[o[2 * bit + 1]];
      value |= static_cast<unsigned>(set) << bit;
    }
    descriptor[byte] = static_cast<uint8_t>(value);
  }
}

OrbExtractor::OrbExtractor(const OrbOptions& options) : options_(options) {
  THROW_CHECK(options_.Check());
  const int num_levels = options_.num_levels;
  scale_factors_ = PyramidScaleFactors(num_levels, options_.scale_factor);
  inv_scale_factors_.resize(num_levels);
  level_sigma2_.resize(num_levels);
  inv_level_sigma2_.resize(num_levels);
  for (int l = 0; l < num_levels; ++l) {
    inv_scale_factors_[l] = 1.0 / scale_factors_[l];
    level_sigma2_[l] = scale_factors_[l] * scale_factors_[l];
    inv_level_sigma2_[l] = 1.0 / level_sigma2_[l];
  }

  // Level l gets num_features * f^l (1 - f) / (1 - f^L), f = 1/scale_factor.
  features_per_level_.assign(num_levels, 0);
  const double f = 1.0 / options_.scale_factor;
  double share = options_.num_features * (1.0 - f) /
                 (1.0 - std::pow(f, static_cast<double>(num_levels)));
  int assigned = 0;
  for (int l = 0; l + 1 < num_levels; ++l) {
    features_per_level_[l] = static_cast<int>(std::lround(share));
    assigned += features_per_level_[l];
    share *= f;
  }
  features_per_level_[num_levels - 1] =
      std::max(options_.num_features - assigned, 0);

  umax_ = CircularPatchHalfWidths(kOrientationPatchRadius);
}

void OrbExtractor::Extract(const cv::Mat& grey, const Camera& camera,
                           std::vector<Keypoint>* keypoints,
                           std::vector<uint8_t>* descriptors) const {
  THROW_CHECK(keypoints != nullptr);
  THROW_CHECK(descriptors != nullptr);
  THROW_CHECK_EQ(grey.type(), CV_8UC1);
  THROW_CHECK_MSG(camera.fx > 0 && camera.fy > 0,
                  "camera intrinsics not set");
  keypoints->clear();
  descriptors->clear();
  const int edge = options_.edge_threshold;

  cv::Mat level = grey;
  for (int l = 0; l < options_.num_levels; ++l) {
    if (l > 0) {
      const cv::Size size(
          static_cast<int>(std::lround(grey.cols * inv_scale_factors_[l])),
          static_cast<int>(std::lround(grey.rows * inv_scale_factors_[l])));
      if (size.width <= 2 * edge || size.height <= 2 * edge) break;
      cv::Mat smaller;
      cv::resize(level, smaller, size, 0, 0, cv::INTER_LINEAR);
      level = smaller;
    }
    const int x0 = edge, y0 = edge;
    const int x1 = level.cols - edge, y1 = level.rows - edge;
    if (x1 <= x0 || y1 <= y0) break;

    const std::vector<Corner> corners =
        DetectInCells(level, x0, y0, x1, y1, options_);
    const std::vector<Corner> kept = DistributeQuadtree(
        corners, x0, y0, x1, y1, features_per_level_[l]);
    if (kept.empty()) continue;

    const cv::Mat smoothed = SmoothLevel(level);
    // Pixel-centre mapping of the resize chain back to level 0: every
    // cv::resize maps x to (x + 0.5) * ratio - 0.5, so the chain telescopes
    // to the level-0 / level-l size ratio. (ORB-SLAM's x * scale is off by
    // (scale - 1) / 2 pixels, 1.3 px at level 7.)
    const double ratio_x = static_cast<double>(grey.cols) / level.cols;
    const double ratio_y = static_cast<double>(grey.rows) / level.rows;
    const size_t first = keypoints->size();
    descriptors->resize((first + kept.size()) * kDescriptorBytes);
    for (size_t i = 0; i < kept.size(); ++i) {
      const Corner& c = kept[i];
      Keypoint kp;
      kp.angle_deg = IntensityCentroidAngle(level, c.x, c.y, umax_);
      kp.octave = l;
      kp.raw_u = static_cast<float>((c.x + 0.5) * ratio_x - 0.5);
      kp.raw_v = static_cast<float>((c.y + 0.5) * ratio_y - 0.5);
      const Eigen::Vector2d undistorted =
          camera.ImageToUndistorted(Eigen::Vector2d(kp.raw_u, kp.raw_v));
      kp.u = static_cast<float>(undistorted.x());
      kp.v = static_cast<float>(undistorted.y());
      ComputeOrbDescriptor(smoothed, c.x, c.y, kp.angle_deg,
                           descriptors->data() + (first + i) * kDescriptorBytes);
      keypoints->push_back(kp);
    }
  }
}

}  // namespace slamdb
