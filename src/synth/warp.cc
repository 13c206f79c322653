#include "synth/warp.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "util/check.h"

namespace slamdb {

RotationWarper::RotationWarper(const Camera& camera) : RotationWarper(camera, camera) {}

RotationWarper::RotationWarper(const Camera& source, const Camera& output)
    : source_(source), camera_(output) {
  THROW_CHECK_MSG(source.Validate().empty(), source.Validate());
  THROW_CHECK_MSG(output.Validate().empty(), output.Validate());
  const int w = output.width, h = output.height;
  rays_.resize(static_cast<size_t>(w) * h);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      rays_[static_cast<size_t>(v) * w + u] =
          output.ImageToNormalized(Eigen::Vector2d(u, v));
    }
  }
  // The source's border (with half a pixel to spare) bounds its field of
  // view.
  auto visit = [&](double u, double v) {
    max_radius_ = std::max(
        max_radius_, source.ImageToNormalized(Eigen::Vector2d(u, v)).norm());
  };
  const int sw = source.width, sh = source.height;
  for (int u = 0; u < sw; ++u) {
    visit(u, -0.5);
    visit(u, sh - 0.5);
  }
  for (int v = 0; v < sh; ++v) {
    visit(-0.5, v);
    visit(sw - 0.5, v);
  }
}

std::optional<Eigen::Vector2d> RotationWarper::Project(
    const Eigen::Vector3d& ray) const {
  if (ray.z() <= 1e-9) return std::nullopt;
  const Eigen::Vector2d n = ray.head<2>() / ray.z();
  // Beyond the border's radius radtan may fold back into the image.
  if (source_.HasDistortion() && n.norm() > max_radius_) return std::nullopt;
  return source_.NormalizedToImage(n);
}

std::optional<Eigen::Vector2d> RotationWarper::SourcePixel(
    const Eigen::Vector2d& out_px,
    const Eigen::Quaterniond& src_from_out) const {
  const Eigen::Vector2d n = camera_.ImageToNormalized(out_px);
  return Project(src_from_out * Eigen::Vector3d(n.x(), n.y(), 1.0));
}

cv::Mat RotationWarper::Warp(const cv::Mat& src,
                             const Eigen::Quaterniond& src_from_out,
                             bool clamp_border, double* valid_fraction) const {
  THROW_CHECK_EQ(src.type(), CV_8UC1);
  THROW_CHECK_EQ(src.cols, source_.width);
  THROW_CHECK_EQ(src.rows, source_.height);
  const int w = camera_.width, h = camera_.height;
  const int sw = source_.width, sh = source_.height;
  const Eigen::Matrix3d r = src_from_out.toRotationMatrix();
  cv::Mat out(h, w, CV_8UC1, cv::Scalar(0));
  size_t valid = 0;
  for (int v = 0; v < h; ++v) {
    uint8_t* row = out.ptr<uint8_t>(v);
    for (int u = 0; u < w; ++u) {
      const Eigen::Vector2d& n = rays_[static_cast<size_t>(v) * w + u];
      const std::optional<Eigen::Vector2d> p =
          Project(r * Eigen::Vector3d(n.x(), n.y(), 1.0));
      if (!p) continue;
      double x = p->x(), y = p->y();
      const bool inside = x >= 0 && y >= 0 && x <= sw - 1 && y <= sh - 1;
      if (inside) ++valid;
      if (!inside && !clamp_border) continue;
      x = std::clamp(x, 0.0, sw - 1.0);
      y = std::clamp(y, 0.0, sh - 1.0);
      const int x0 = std::min(static_cast<int>(x), std::max(sw - 2, 0));
      const int y0 = std::min(static_cast<int>(y), std::max(sh - 2, 0));
      const int x1 = std::min(x0 + 1, sw - 1), y1 = std::min(y0 + 1, sh - 1);
      const double ax = x - x0, ay = y - y0;
      const uint8_t* r0 = src.ptr<uint8_t>(y0);
      const uint8_t* r1 = src.ptr<uint8_t>(y1);
      const double top = r0[x0] + ax * (r0[x1] - r0[x0]);
      const double bottom = r1[x0] + ax * (r1[x1] - r1[x0]);
      row[u] = cv::saturate_cast<uint8_t>(top + ay * (bottom - top));
    }
  }
  if (valid_fraction) {
    *valid_fraction = static_cast<double>(valid) / (static_cast<double>(w) * h);
  }
  return out;
}

double RotationWarper::MaxDisplacementPx(
    const Eigen::Quaterniond& src_from_out) const {
  constexpr int kGrid = 16;
  double max_d = 0;
  for (int i = 0; i <= kGrid; ++i) {
    for (int j = 0; j <= kGrid; ++j) {
      const Eigen::Vector2d p((camera_.width - 1) * i / double(kGrid),
                              (camera_.height - 1) * j / double(kGrid));
      const std::optional<Eigen::Vector2d> q = SourcePixel(p, src_from_out);
      if (!q) return std::numeric_limits<double>::infinity();
      max_d = std::max(max_d, (*q - p).norm());
    }
  }
  return max_d;
}

}  // namespace slamdb
