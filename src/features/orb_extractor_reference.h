// Test only: a plain reference implementation of OrbExtractor::Extract, to
// check the optimized one bit for bit. Every stage is the simplest code
// with the documented result, on OpenCV where OpenCV defines it: a fresh
// cv::resize per level, cv::FAST (first pass over the region, then each
// cell without a corner alone at the low threshold), the quadtree with a
// vector per node (the code before a71e9e8), cv::ORB's smoothing (Gaussian
// blur of a view into a reflect-padded copy), moments and binary tests
// summed pixel by pixel. Slow; allocates freely.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "features/orb_extractor.h"
#include "features/orb_pattern.h"

namespace slamdb {
namespace test {
namespace reference {

struct Corner {
  int x = 0, y = 0;
  float response = 0;
};

inline bool Stronger(const Corner& a, const Corner& b) {
  if (a.response != b.response) return a.response > b.response;
  if (a.y != b.y) return a.y < b.y;
  return a.x < b.x;
}

// cv::FAST with non-maximum suppression on `rect` grown by its radius.
inline void AppendFast(const cv::Mat& level, const cv::Rect& rect,
                       int threshold, std::vector<Corner>* corners) {
  const cv::Rect roi(rect.x - 3, rect.y - 3, rect.width + 6, rect.height + 6);
  std::vector<cv::KeyPoint> found;
  cv::FAST(level(roi), found, threshold, true);
  for (const cv::KeyPoint& k : found) {
    Corner c;
    c.x = static_cast<int>(std::lround(k.pt.x)) + roi.x;
    c.y = static_cast<int>(std::lround(k.pt.y)) + roi.y;
    c.response = k.response;
    corners->push_back(c);
  }
}

inline std::vector<Corner> Detect(const cv::Mat& level, const cv::Rect& region,
                                  const OrbOptions& options) {
  std::vector<Corner> corners;
  AppendFast(level, region, options.fast_threshold, &corners);
  const int num_cols =
      std::max(1, static_cast<int>(std::lround(
                      static_cast<double>(region.width) / options.cell_size)));
  const int num_rows =
      std::max(1, static_cast<int>(std::lround(
                      static_cast<double>(region.height) / options.cell_size)));
  const int cell_w = (region.width + num_cols - 1) / num_cols;
  const int cell_h = (region.height + num_rows - 1) / num_rows;
  const std::vector<Corner> first_pass = corners;
  for (int row = 0; row < num_rows; ++row) {
    for (int col = 0; col < num_cols; ++col) {
      const int x0 = region.x + col * cell_w;
      const int y0 = region.y + row * cell_h;
      const int x1 = std::min(x0 + cell_w, region.x + region.width);
      const int y1 = std::min(y0 + cell_h, region.y + region.height);
      if (x1 <= x0 || y1 <= y0) continue;
      bool filled = false;
      for (const Corner& c : first_pass) {
        filled |= c.x >= x0 && c.x < x1 && c.y >= y0 && c.y < y1;
      }
      if (!filled) {
        AppendFast(level, cv::Rect(x0, y0, x1 - x0, y1 - y0),
                   options.min_fast_threshold, &corners);
      }
    }
  }
  return corners;
}

struct QuadNode {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  std::vector<int> members;
  bool CanSplit() const {
    return members.size() > 1 && (x1 - x0 > 1.0 || y1 - y0 > 1.0);
  }
};

inline void SplitNode(const QuadNode& node, const std::vector<Corner>& corners,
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

inline std::vector<Corner> Distribute(const std::vector<Corner>& corners,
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
  nodes.erase(
      std::remove_if(nodes.begin(), nodes.end(),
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
    for (size_t i = 0; i < nodes.size(); ++i) {
      if (!was_split[i]) next.push_back(std::move(nodes[i]));
    }
    for (QuadNode& c : children) next.push_back(std::move(c));
    nodes = std::move(next);
  }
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
  std::sort(kept.begin(), kept.end(), [](const Corner& a, const Corner& b) {
    return a.y != b.y ? a.y < b.y : a.x < b.x;
  });
  return kept;
}

// As cv::ORB smooths a level: a 7x7, sigma 2 Gaussian on a view into the
// level padded by reflection.
inline cv::Mat Smooth(const cv::Mat& level) {
  cv::Mat padded;
  cv::copyMakeBorder(level, padded, 3, 3, 3, 3, cv::BORDER_REFLECT_101);
  cv::Mat smoothed = padded(cv::Rect(3, 3, level.cols, level.rows));
  cv::GaussianBlur(smoothed, smoothed, cv::Size(7, 7), 2, 2,
                   cv::BORDER_REFLECT_101);
  return smoothed;
}

inline float Angle(const cv::Mat& level, int x, int y,
                   const std::vector<int>& umax) {
  const int radius = static_cast<int>(umax.size()) - 1;
  int64_t m10 = 0, m01 = 0;
  for (int v = -radius; v <= radius; ++v) {
    for (int u = -umax[std::abs(v)]; u <= umax[std::abs(v)]; ++u) {
      const int value = level.at<uint8_t>(y + v, x + u);
      m10 += u * value;
      m01 += v * value;
    }
  }
  double angle =
      std::atan2(static_cast<double>(m01), static_cast<double>(m10)) * 180.0 /
      CV_PI;
  if (angle < 0) angle += 360.0;
  float result = static_cast<float>(angle);
  if (result >= 360.f) result = 0.f;
  return result;
}

// rBRIEF as OpenCV's ORB computes it, one test at a time.
inline void Describe(const cv::Mat& smoothed, int x, int y, float angle_deg,
                     uint8_t* descriptor) {
  const float angle = angle_deg * static_cast<float>(CV_PI / 180.0);
  const float a = std::cos(angle), b = std::sin(angle);
  auto sample = [&](int px, int py) {
    const int dx = cvRound(px * a - py * b);
    const int dy = cvRound(px * b + py * a);
    return smoothed.at<uint8_t>(y + dy, x + dx);
  };
  for (int byte = 0; byte < kDescriptorBytes; ++byte) {
    unsigned value = 0;
    for (int bit = 0; bit < 8; ++bit) {
      const int8_t* t = internal::kOrbPattern31[8 * byte + bit];
      if (sample(t[0], t[1]) < sample(t[2], t[3])) value |= 1u << bit;
    }
    descriptor[byte] = static_cast<uint8_t>(value);
  }
}

// What OrbExtractor(options).Extract(grey, camera, ...) must return.
inline void Extract(const OrbExtractor& extractor, const cv::Mat& grey,
                    const Camera& camera, std::vector<Keypoint>* keypoints,
                    std::vector<uint8_t>* descriptors) {
  const OrbOptions& options = extractor.Options();
  const std::vector<int> umax =
      CircularPatchHalfWidths(kOrientationPatchRadius);
  keypoints->clear();
  descriptors->clear();
  const int edge = options.edge_threshold;
  cv::Mat level = grey;
  for (int l = 0; l < options.num_levels; ++l) {
    if (l > 0) {
      const double inv_scale = extractor.InvScaleFactors()[l];
      const cv::Size size(static_cast<int>(std::lround(grey.cols * inv_scale)),
                          static_cast<int>(std::lround(grey.rows * inv_scale)));
      if (size.width <= 2 * edge || size.height <= 2 * edge) break;
      cv::Mat smaller;
      cv::resize(level, smaller, size, 0, 0, cv::INTER_LINEAR);
      level = smaller;
    }
    const int x0 = edge, y0 = edge;
    const int x1 = level.cols - edge, y1 = level.rows - edge;
    if (x1 <= x0 || y1 <= y0) break;
    const std::vector<Corner> kept =
        Distribute(Detect(level, cv::Rect(x0, y0, x1 - x0, y1 - y0), options),
                   x0, y0, x1, y1, extractor.FeaturesPerLevel()[l]);
    if (kept.empty()) continue;
    const cv::Mat smoothed = Smooth(level);
    const double ratio_x = static_cast<double>(grey.cols) / level.cols;
    const double ratio_y = static_cast<double>(grey.rows) / level.rows;
    for (const Corner& c : kept) {
      Keypoint kp;
      kp.angle_deg = Angle(level, c.x, c.y, umax);
      kp.octave = l;
      kp.raw_u = static_cast<float>((c.x + 0.5) * ratio_x - 0.5);
      kp.raw_v = static_cast<float>((c.y + 0.5) * ratio_y - 0.5);
      const Eigen::Vector2d undistorted =
          camera.ImageToUndistorted(Eigen::Vector2d(kp.raw_u, kp.raw_v));
      kp.u = static_cast<float>(undistorted.x());
      kp.v = static_cast<float>(undistorted.y());
      keypoints->push_back(kp);
      descriptors->resize(descriptors->size() + kDescriptorBytes);
      Describe(smoothed, c.x, c.y, kp.angle_deg,
               descriptors->data() + descriptors->size() - kDescriptorBytes);
    }
  }
}

}  // namespace reference
}  // namespace test
}  // namespace slamdb
