// Micro-benchmark of OrbExtractor::Extract on a real image sequence.
//
//   orb_extractor_bench DATASET_DIR [--frames N] [--features F]
//       [--repeats R] [--threads T] [--dump FILE] [--save-frames FILE]
//
// Decodes the first N frames once (not timed), then runs Extract over all of
// them R times and reports the per-frame wall time of each pass, the
// fastest pass and the median one: on a shared machine the fastest pass is
// the most repeatable number. Also reports the keypoint count, a checksum
// of the whole output (to compare two builds) and, separately, what the
// per-keypoint Camera::ImageToUndistorted inside Extract costs. --threads
// calls cv::setNumThreads(T) first (T = 1: OpenCV runs serially); without
// it OpenCV keeps its default. --dump writes every keypoint and descriptor
// as text, for a diff between builds. --save-frames writes the decoded
// frames and the camera for orb_extractor_replay (which runs under
// Valgrind; this tool does not, see orb_bench_frames.h).
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "features/orb_bench_frames.h"
#include "features/orb_extractor.h"
#include "io/dataset.h"
#include "io/image.h"
#include "util/timer.h"

namespace slamdb {
namespace {

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int Usage() {
  std::fprintf(stderr,
               "usage: orb_extractor_bench DATASET_DIR [--frames N] "
               "[--features F] [--repeats R] [--threads T] [--dump FILE] "
               "[--save-frames FILE]\n");
  return 2;
}

int Run(int argc, char** argv) {
  if (argc < 2) return Usage();
  const std::string dir = argv[1];
  int frames = 100, features = 1500, repeats = 5, threads = -2;
  std::string dump_path, frames_path;
  for (int i = 2; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) return Usage();
    const char* value = argv[++i];
    if (flag == "--frames") {
      frames = std::atoi(value);
    } else if (flag == "--features") {
      features = std::atoi(value);
    } else if (flag == "--repeats") {
      repeats = std::atoi(value);
    } else if (flag == "--threads") {
      threads = std::atoi(value);
    } else if (flag == "--dump") {
      dump_path = value;
    } else if (flag == "--save-frames") {
      frames_path = value;
    } else {
      return Usage();
    }
  }
  if (frames <= 0 || features <= 0 || repeats <= 0) return Usage();
  if (threads != -2) cv::setNumThreads(threads);

  const Dataset dataset = OpenDataset(dir);
  if (!dataset.camera) {
    std::fprintf(stderr, "%s: no camera\n", dir.c_str());
    return 1;
  }
  const Camera& camera = dataset.camera->camera;
  frames = std::min<int>(frames, static_cast<int>(dataset.frames.size()));
  std::vector<cv::Mat> images(frames);
  for (int i = 0; i < frames; ++i) {
    std::string error;
    if (!ReadGreyImage(dataset.ImagePath(i), &images[i], &error)) {
      std::fprintf(stderr, "%s\n", error.c_str());
      return 1;
    }
  }

  if (!frames_path.empty() &&
      !orb_bench::WriteFrames(frames_path, camera, images)) {
    std::fprintf(stderr, "cannot write %s\n", frames_path.c_str());
    return 1;
  }

  OrbOptions options;
  options.num_features = features;
  const OrbExtractor extractor(options);
  std::vector<std::vector<Keypoint>> keypoints(frames);
  std::vector<std::vector<uint8_t>> descriptors(frames);
  // One untimed pass: page faults, OpenCV's lazy initialisation.
  for (int i = 0; i < frames; ++i) {
    extractor.Extract(images[i], camera, &keypoints[i], &descriptors[i]);
  }
  std::vector<double> pass_ms;
  for (int r = 0; r < repeats; ++r) {
    const Timer timer;
    for (int i = 0; i < frames; ++i) {
      extractor.Extract(images[i], camera, &keypoints[i], &descriptors[i]);
    }
    pass_ms.push_back(timer.ElapsedMs() / frames);
    std::printf("pass %d: %.3f ms/frame\n", r, pass_ms.back());
  }

  // The undistortion Extract does per keypoint, timed on its own.
  std::vector<double> undistort_ms;
  double sink = 0;
  for (int r = 0; r < repeats; ++r) {
    const Timer timer;
    for (int i = 0; i < frames; ++i) {
      for (const Keypoint& kp : keypoints[i]) {
        sink += camera.ImageToUndistorted(Eigen::Vector2d(kp.raw_u, kp.raw_v))
                    .x();
      }
    }
    undistort_ms.push_back(timer.ElapsedMs() / frames);
  }

  const uint64_t hash = orb_bench::OutputChecksum(keypoints, descriptors);
  size_t total = 0;
  std::vector<size_t> per_level(options.num_levels, 0);
  for (int i = 0; i < frames; ++i) {
    total += keypoints[i].size();
    for (const Keypoint& kp : keypoints[i]) ++per_level[kp.octave];
  }
  std::printf("frames %d features %d threads %d (opencv reports %d)\n",
              frames, features, threads, cv::getNumThreads());
  std::printf("extract ms/frame: min %.3f median %.3f\n",
              *std::min_element(pass_ms.begin(), pass_ms.end()),
              Median(pass_ms));
  std::printf("undistort ms/frame: min %.3f median %.3f (sink %.1f)\n",
              *std::min_element(undistort_ms.begin(), undistort_ms.end()),
              Median(undistort_ms), sink);
  std::printf("keypoints/frame %.1f; per level:", double(total) / frames);
  for (size_t n : per_level) std::printf(" %.1f", double(n) / frames);
  std::printf("\nchecksum %016llx\n", static_cast<unsigned long long>(hash));

  if (!dump_path.empty()) {
    FILE* out = std::fopen(dump_path.c_str(), "w");
    if (out == nullptr) return 1;
    for (int i = 0; i < frames; ++i) {
      for (size_t k = 0; k < keypoints[i].size(); ++k) {
        const Keypoint& kp = keypoints[i][k];
        std::fprintf(out, "%d %d %.3f %.3f %.6f %d ", i, static_cast<int>(k),
                     kp.raw_u, kp.raw_v, kp.angle_deg, kp.octave);
        for (int b = 0; b < kDescriptorBytes; ++b) {
          std::fprintf(out, "%02x", descriptors[i][k * kDescriptorBytes + b]);
        }
        std::fprintf(out, "\n");
      }
    }
    std::fclose(out);
  }
  return 0;
}

}  // namespace
}  // namespace slamdb

int main(int argc, char** argv) { return slamdb::Run(argc, argv); }
