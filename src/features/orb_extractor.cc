#include "features/orb_extractor.h"

#include <cstring>

#include <opencv2/features2d.hpp>

#include "util/check.h"

namespace slamdb {

bool OrbOptions::Check() const {
  return num_features > 0 && num_levels >= 1 && scale_factor > 1.0 &&
         fast_threshold > 0 && edge_threshold > 0;
}

OrbExtractor::OrbExtractor(const OrbOptions& options) : options_(options) {
  THROW_CHECK(options_.Check());
  orb_ = cv::ORB::create(options_.num_features,
                         static_cast<float>(options_.scale_factor),
                         options_.num_levels, options_.edge_threshold, 0, 2,
                         cv::ORB::HARRIS_SCORE, 31, options_.fast_threshold);
}

void OrbExtractor::Extract(const cv::Mat& grey, const Camera& camera,
                           std::vector<Keypoint>* keypoints,
                           std::vector<uint8_t>* descriptors) const {
  THROW_CHECK_EQ(grey.type(), CV_8UC1);
  std::vector<cv::KeyPoint> cv_keypoints;
  cv::Mat cv_descriptors;
  orb_->detectAndCompute(grey, cv::noArray(), cv_keypoints, cv_descriptors);
  keypoints->clear();
  keypoints->reserve(cv_keypoints.size());
  for (const cv::KeyPoint& k : cv_keypoints) {
    Keypoint kp;
    kp.raw_u = k.pt.x;
    kp.raw_v = k.pt.y;
    const Eigen::Vector2d u = camera.ImageToUndistorted(Eigen::Vector2d(k.pt.x, k.pt.y));
    kp.u = static_cast<float>(u.x());
    kp.v = static_cast<float>(u.y());
    kp.angle_deg = k.angle;
    kp.octave = k.octave;
    keypoints->push_back(kp);
  }
  descriptors->assign(cv_keypoints.size() * kDescriptorBytes, 0);
  if (!cv_keypoints.empty()) {
    THROW_CHECK_EQ(cv_descriptors.cols, kDescriptorBytes);
    for (int i = 0; i < cv_descriptors.rows; ++i) {
      std::memcpy(descriptors->data() + i * kDescriptorBytes,
                  cv_descriptors.ptr<uint8_t>(i), kDescriptorBytes);
    }
  }
}

}  // namespace slamdb
