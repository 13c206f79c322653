// Exact pure-rotation warps through a camera model. A camera rotated about
// its centre by `src_from_out` (world_from_out = world_from_src *
// Rigid3d(src_from_out, 0)) sees, at output pixel p, the ray
// src_from_out * [ImageToNormalized(p); 1] of the source camera; projecting
// that ray with NormalizedToImage gives the source pixel. Without distortion
// this is the homography K R K^-1; with distortion it stays exact. With two
// cameras the output pixel's ray is the output camera's and the source pixel
// the source camera's: a sequence re-rendered through another lens (a
// fisheye from a pinhole) from the same centre of projection.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "geometry/camera.h"

namespace slamdb {

class RotationWarper {
 public:
  // Precomputes the normalized ray of every output pixel (the costly part
  // with distortion), so warping many frames of one camera is cheap.
  explicit RotationWarper(const Camera& camera);
  // Output images of `output`'s size and model, sampled from images of
  // `source`'s.
  RotationWarper(const Camera& source, const Camera& output);

  // Where output pixel `out_px` samples the source, or nullopt when the ray
  // leaves the source camera's field of view (behind it, or, with
  // distortion, beyond the normalized radius the image border reaches, where
  // radtan distortion may fold back). The pixel may lie outside the image.
  std::optional<Eigen::Vector2d> SourcePixel(
      const Eigen::Vector2d& out_px,
      const Eigen::Quaterniond& src_from_out) const;

  // Warps a CV_8UC1 image by bilinear sampling (pixel centres at integer
  // coordinates, as Camera). Output pixels without a source are black; with
  // `clamp_border` rays inside the field of view that land just outside the
  // pixel grid take the nearest border pixel instead (for sub-pixel jitter).
  // `valid_fraction` (optional) receives the fraction of pixels with a source
  // inside the image.
  cv::Mat Warp(const cv::Mat& src, const Eigen::Quaterniond& src_from_out,
               bool clamp_border = false,
               double* valid_fraction = nullptr) const;

  // Largest |SourcePixel(p) - p| over a 17 x 17 grid spanning the image
  // (corners included); infinity when a grid point has no source.
  double MaxDisplacementPx(const Eigen::Quaterniond& src_from_out) const;

  const Camera& camera() const { return camera_; }  // The output camera.

 private:
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& ray) const;

  Camera source_;
  Camera camera_;
  std::vector<Eigen::Vector2d> rays_;  // Normalized, per output pixel.
  double max_radius_ = 0;  // Largest normalized radius on the source's border.
};

}  // namespace slamdb
