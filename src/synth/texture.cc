#include "synth/texture.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "util/check.h"

namespace slamdb {

uint64_t MixSeed(uint64_t seed, uint64_t salt) {
  uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (salt + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

cv::Mat MakeProceduralTexture(int width, int height, uint64_t seed,
                              int min_feature_texels) {
  THROW_CHECK_GT(width, 0);
  THROW_CHECK_GT(height, 0);
  THROW_CHECK_GE(min_feature_texels, 1);
  cv::RNG rng(MixSeed(seed, 0x7e87));
  cv::Mat tex(height, width, CV_8UC1, cv::Scalar(rng.uniform(60, 200)));
  // Scales from coarse to fine, halving each time; the number of shapes per
  // scale keeps the covered area per scale roughly constant, so every scale
  // stays visible through the later, finer layers.
  const double coarse =
      std::max<double>(min_feature_texels, std::min(width, height) / 4.0);
  const int levels = std::max(
      1,
      static_cast<int>(std::floor(std::log2(coarse / min_feature_texels))) + 1);
  for (int level = 0; level < levels; ++level) {
    const double scale = coarse / std::ldexp(1.0, level);
    // Covered area per scale falls from 0.7 (coarse) to 0.25 (fine): the
    // coarse layers stay visible through the fine ones, and the texture
    // keeps structure at every scale instead of turning into noise.
    const double coverage =
        levels == 1 ? 0.5 : 0.7 - 0.45 * level / (levels - 1.0);
    const double count_f = coverage * width * height / (scale * scale);
    const int count = static_cast<int>(std::min(count_f, 2.0e5));
    for (int i = 0; i < count; ++i) {
      const cv::Point2f c(rng.uniform(0.f, static_cast<float>(width)),
                          rng.uniform(0.f, static_cast<float>(height)));
      const float a = static_cast<float>(scale * rng.uniform(0.5, 1.5));
      const float b = static_cast<float>(scale * rng.uniform(0.3, 1.2));
      const cv::Scalar grey(rng.uniform(0, 256));
      const int shape = rng.uniform(0, 10);
      if (shape < 5) {
        // Rectangles, mostly axis-aligned: clean L and T corners.
        const float angle =
            shape < 3 ? 0.f : static_cast<float>(rng.uniform(0.0, CV_PI));
        const cv::RotatedRect r(c, cv::Size2f(a, b), angle * 180.f / CV_PI);
        cv::Point2f p[4];
        r.points(p);
        std::vector<cv::Point> poly;
        for (const auto& q : p) poly.emplace_back(cvRound(q.x), cvRound(q.y));
        cv::fillConvexPoly(tex, poly, grey, cv::LINE_8);
      } else if (shape < 7) {
        // Triangles: sharp corners at varied angles.
        std::vector<cv::Point> tri;
        for (int k = 0; k < 3; ++k) {
          tri.emplace_back(cvRound(c.x + rng.uniform(-a, a)),
                           cvRound(c.y + rng.uniform(-a, a)));
        }
        cv::fillConvexPoly(tex, tri, grey, cv::LINE_8);
      } else if (shape < 9) {
        cv::ellipse(
            tex, cv::Point(cvRound(c.x), cvRound(c.y)),
            cv::Size(std::max(1, cvRound(a / 2)), std::max(1, cvRound(b / 2))),
            rng.uniform(0.0, 180.0), 0, 360, grey, cv::FILLED, cv::LINE_8);
      } else {
        // Strokes: short thick polylines.
        const cv::Point p0(cvRound(c.x), cvRound(c.y));
        const cv::Point p1(cvRound(c.x + rng.uniform(-2 * a, 2 * a)),
                           cvRound(c.y + rng.uniform(-2 * a, 2 * a)));
        const cv::Point p2(cvRound(p1.x + rng.uniform(-a, a)),
                           cvRound(p1.y + rng.uniform(-a, a)));
        const int thickness = std::max(1, cvRound(b / 3));
        cv::line(tex, p0, p1, grey, thickness, cv::LINE_8);
        cv::line(tex, p1, p2, grey, thickness, cv::LINE_8);
      }
    }
  }
  // A touch of smoothing so single texels do not alias when rendered.
  cv::GaussianBlur(tex, tex, cv::Size(0, 0), 0.6);
  return tex;
}

}  // namespace slamdb
