// Test-only helpers of the features tests: synthetic textured images and the
// real vamr_desk sequence. Not part of slamdb_features.
#pragma once

#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "geometry/camera.h"
#include "test_paths.h"

namespace slamdb {
namespace test {

// A grey image of random overlapping rectangles and ellipses (fixed seed),
// lightly smoothed: plenty of corners everywhere, no noise.
inline cv::Mat SyntheticTexture(int width, int height, uint64_t seed = 1) {
  cv::RNG rng(seed);
  cv::Mat image(height, width, CV_8UC1, cv::Scalar(128));
  const int num_shapes = width * height / 300;
  for (int i = 0; i < num_shapes; ++i) {
    const cv::Point center(rng.uniform(-10, width + 10),
                           rng.uniform(-10, height + 10));
    const int a = rng.uniform(3, 30);
    const int b = rng.uniform(3, 30);
    const cv::Scalar value(rng.uniform(0, 256));
    if (rng.uniform(0, 2) == 0) {
      cv::rectangle(image, center - cv::Point(a, b), center + cv::Point(a, b),
                    value, cv::FILLED);
    } else {
      cv::ellipse(image, center, cv::Size(a, b), rng.uniform(0, 180), 0, 360,
                  value, cv::FILLED);
    }
  }
  cv::GaussianBlur(image, image, cv::Size(3, 3), 0.8);
  return image;
}

// A distortion-free camera of the image's size.
inline Camera PinholeCamera(int width, int height) {
  Camera camera;
  camera.width = width;
  camera.height = height;
  camera.fx = camera.fy = 400;
  camera.cx = width / 2.0;
  camera.cy = height / 2.0;
  return camera;
}

// Root of the vamr_desk sequence, or "" when the shared data is absent.
inline std::string VamrDeskDir() {
  const std::string dir = std::string(SLAMDB_SHARED_DATA_DIR) + "/vamr_desk";
  std::ifstream probe(dir + "/camera.yaml");
  return probe.good() ? dir : std::string();
}

// Reads the flat "key: value" camera.yaml of a shared sequence.
inline Camera ReadCameraYaml(const std::string& path) {
  std::ifstream in(path);
  std::map<std::string, double> values;
  std::string line;
  while (std::getline(in, line)) {
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    const size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::istringstream value(line.substr(colon + 1));
    double v = 0;
    if (value >> v) {
      std::string key = line.substr(0, colon);
      key.erase(0, key.find_first_not_of(" \t"));
      key.erase(key.find_last_not_of(" \t") + 1);
      values[key] = v;
    }
  }
  Camera camera;
  camera.width = static_cast<int>(values["width"]);
  camera.height = static_cast<int>(values["height"]);
  camera.fx = values["fx"];
  camera.fy = values["fy"];
  camera.cx = values["cx"];
  camera.cy = values["cy"];
  camera.k1 = values["k1"];
  camera.k2 = values["k2"];
  camera.p1 = values["p1"];
  camera.p2 = values["p2"];
  camera.k3 = values["k3"];
  return camera;
}

// Frame `index` (1-based, as the file names) of vamr_desk, grey.
inline cv::Mat ReadVamrDeskFrame(const std::string& dir, int index) {
  char name[64];
  std::snprintf(name, sizeof(name), "/images/img_%04d.jpg", index);
  return cv::imread(dir + name, cv::IMREAD_GRAYSCALE);
}

}  // namespace test
}  // namespace slamdb
