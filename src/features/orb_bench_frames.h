// Decoded grey frames and their camera in one flat file, so that
// orb_extractor_replay can run OrbExtractor::Extract without OpenCV's image
// codecs. (libopencv_imgcodecs loads libhwy, whose start-up code uses an
// instruction Valgrind 3.19 does not know, so nothing linking it runs under
// cachegrind or callgrind.) Only for the ORB tools in this directory.
//
// Layout, native byte order: "SLDBFRM1", the Camera fields (int32 width and
// height, 11 doubles fx fy cx cy k1 k2 p1 p2 k3 k4, int32 model), int32
// frame count, then per frame int32 cols, int32 rows, cols * rows bytes.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "features/keypoint.h"
#include "geometry/camera.h"

namespace slamdb {
namespace orb_bench {

inline bool WriteFrames(const std::string& path, const Camera& camera,
                        const std::vector<cv::Mat>& frames) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return false;
  bool ok = std::fwrite("SLDBFRM1", 1, 8, f) == 8;
  const int32_t size[2] = {camera.width, camera.height};
  const double params[10] = {camera.fx, camera.fy, camera.cx, camera.cy,
                             camera.k1, camera.k2, camera.p1, camera.p2,
                             camera.k3, camera.k4};
  const int32_t model = static_cast<int32_t>(camera.model);
  const int32_t count = static_cast<int32_t>(frames.size());
  ok = ok && std::fwrite(size, sizeof(size), 1, f) == 1 &&
       std::fwrite(params, sizeof(params), 1, f) == 1 &&
       std::fwrite(&model, sizeof(model), 1, f) == 1 &&
       std::fwrite(&count, sizeof(count), 1, f) == 1;
  for (const cv::Mat& frame : frames) {
    const cv::Mat dense = frame.isContinuous() ? frame : frame.clone();
    const int32_t dims[2] = {dense.cols, dense.rows};
    ok = ok && dense.type() == CV_8UC1 &&
         std::fwrite(dims, sizeof(dims), 1, f) == 1 &&
         std::fwrite(dense.data, dense.total(), 1, f) == 1;
  }
  return std::fclose(f) == 0 && ok;
}

inline bool ReadFrames(const std::string& path, Camera* camera,
                       std::vector<cv::Mat>* frames) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return false;
  char magic[8];
  int32_t size[2], model = 0, count = 0;
  double params[10];
  bool ok = std::fread(magic, 1, 8, f) == 8 &&
            std::memcmp(magic, "SLDBFRM1", 8) == 0 &&
            std::fread(size, sizeof(size), 1, f) == 1 &&
            std::fread(params, sizeof(params), 1, f) == 1 &&
            std::fread(&model, sizeof(model), 1, f) == 1 &&
            std::fread(&count, sizeof(count), 1, f) == 1 && count >= 0;
  if (ok) {
    camera->width = size[0];
    camera->height = size[1];
    camera->fx = params[0];
    camera->fy = params[1];
    camera->cx = params[2];
    camera->cy = params[3];
    camera->k1 = params[4];
    camera->k2 = params[5];
    camera->p1 = params[6];
    camera->p2 = params[7];
    camera->k3 = params[8];
    camera->k4 = params[9];
    camera->model = static_cast<CameraModel>(model);
  }
  frames->clear();
  for (int32_t i = 0; ok && i < count; ++i) {
    int32_t dims[2];
    ok =
        std::fread(dims, sizeof(dims), 1, f) == 1 && dims[0] > 0 && dims[1] > 0;
    if (!ok) break;
    cv::Mat frame(dims[1], dims[0], CV_8UC1);
    ok = std::fread(frame.data, frame.total(), 1, f) == 1;
    frames->push_back(frame);
  }
  std::fclose(f);
  return ok;
}

// FNV-1a over raw bytes.
inline void Hash(const void* data, size_t size, uint64_t* h) {
  const auto* p = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < size; ++i) {
    *h ^= p[i];
    *h *= 1099511628211ull;
  }
}

// The checksum orb_extractor_bench prints: every keypoint's bytes, then the
// frame's descriptors, frame by frame.
inline uint64_t OutputChecksum(
    const std::vector<std::vector<Keypoint>>& keypoints,
    const std::vector<std::vector<uint8_t>>& descriptors) {
  uint64_t hash = 1469598103934665603ull;
  for (size_t i = 0; i < keypoints.size(); ++i) {
    for (const Keypoint& kp : keypoints[i]) Hash(&kp, sizeof(kp), &hash);
    Hash(descriptors[i].data(), descriptors[i].size(), &hash);
  }
  return hash;
}

}  // namespace orb_bench
}  // namespace slamdb
