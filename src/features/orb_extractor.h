// ORB features on an image pyramid, with keypoints undistorted through the
// camera model. The only layer that touches OpenCV's feature APIs.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "geometry/camera.h"
#include <vector>

#include "features/keypoint.h"

namespace slamdb {

struct OrbOptions {
  int num_features = 1500;
  int num_levels = 8;
  double scale_factor = 1.2;
  int fast_threshold = 20;
  int edge_threshold = 19;
  bool Check() const;
};

class OrbExtractor {
 public:
  explicit OrbExtractor(const OrbOptions& options);

  // Detects and describes features in a grey (CV_8UC1) image. Fills
  // keypoints (raw and undistorted positions) and descriptors.
  void Extract(const cv::Mat& grey, const Camera& camera,
               std::vector<Keypoint>* keypoints,
               std::vector<uint8_t>* descriptors) const;

 private:
  OrbOptions options_;
  cv::Ptr<cv::Feature2D> orb_;
};

}  // namespace slamdb
