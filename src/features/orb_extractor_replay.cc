// OrbExtractor::Extract on frames saved by orb_extractor_bench --save-frames,
// linked without OpenCV's image codecs so that it runs under Valgrind:
//
//   orb_extractor_bench DATASET --frames 20 --save-frames frames.bin
//   valgrind --tool=cachegrind orb_extractor_replay frames.bin
//
// Runs Extract over every frame R times (default 1) and prints the
// per-frame wall time of the fastest pass and the checksum
// orb_extractor_bench prints for the same frames and features. --threads
// calls cv::setNumThreads(T) first, as the bench does; use 1 for
// instruction counts (cv::resize splits its work by thread, and under
// Valgrind the split, hence the count, varies from run to run).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "features/orb_bench_frames.h"
#include "features/orb_extractor.h"
#include "util/timer.h"

namespace slamdb {
namespace {

int Usage() {
  std::fprintf(stderr,
               "usage: orb_extractor_replay FRAMES_FILE [--features F] "
               "[--repeats R] [--threads T]\n");
  return 2;
}

int Run(int argc, char** argv) {
  if (argc < 2) return Usage();
  int features = 1500, repeats = 1, threads = -2;
  for (int i = 2; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) return Usage();
    const char* value = argv[++i];
    if (flag == "--features") {
      features = std::atoi(value);
    } else if (flag == "--repeats") {
      repeats = std::atoi(value);
    } else if (flag == "--threads") {
      threads = std::atoi(value);
    } else {
      return Usage();
    }
  }
  if (features <= 0 || repeats <= 0) return Usage();
  if (threads != -2) cv::setNumThreads(threads);
  Camera camera;
  std::vector<cv::Mat> images;
  if (!orb_bench::ReadFrames(argv[1], &camera, &images) || images.empty()) {
    std::fprintf(stderr, "cannot read frames from %s\n", argv[1]);
    return 1;
  }
  const int frames = static_cast<int>(images.size());
  OrbOptions options;
  options.num_features = features;
  const OrbExtractor extractor(options);
  std::vector<std::vector<Keypoint>> keypoints(frames);
  std::vector<std::vector<uint8_t>> descriptors(frames);
  double best_ms = 0;
  for (int r = 0; r < repeats; ++r) {
    const Timer timer;
    for (int i = 0; i < frames; ++i) {
      extractor.Extract(images[i], camera, &keypoints[i], &descriptors[i]);
    }
    const double ms = timer.ElapsedMs() / frames;
    best_ms = r == 0 ? ms : std::min(best_ms, ms);
  }
  std::printf("frames %d features %d extract ms/frame (fastest of %d) %.3f\n",
              frames, features, repeats, best_ms);
  std::printf("checksum %016llx\n",
              static_cast<unsigned long long>(
                  orb_bench::OutputChecksum(keypoints, descriptors)));
  return 0;
}

}  // namespace
}  // namespace slamdb

int main(int argc, char** argv) { return slamdb::Run(argc, argv); }
