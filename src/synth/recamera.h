// A real sequence seen through another camera (issue 19's fisheye test
// input): every output pixel takes the source pixel its ray falls on
// (RotationWarper with two cameras, bilinear), exactly through both models,
// from the same centre of projection and orientation, so the ground truth
// holds unchanged. Pixels whose rays the source never saw are black.
#pragma once

#include <string>

#include "geometry/camera.h"
#include "synth/progress.h"

namespace slamdb {

struct RecameraOptions {
  std::string input_dir;   // rgb.txt layout with its camera file.
  std::string output_dir;  // Written atomically; must not exist unless overwrite.
  Camera camera;           // The output camera (valid, size included).
  int max_frames = 0;      // Keep only the first N input frames; 0 = all.
  bool overwrite = false;
  std::string command_line;  // Recorded in README.txt.
};

struct RecameraResult {
  int frames = 0;
  double mean_valid_fraction = 0;  // Of output pixels with a source pixel.
};

// Writes OUT/images/%06d.png, rgb.txt (the input's timestamps), camera.yaml
// (options.camera with the input's fps), groundtruth.txt (the input's,
// copied) and README.txt. Throws InputError naming the file for unreadable
// inputs or an existing output.
RecameraResult RecameraSequence(const RecameraOptions& options,
                                const ProgressCallback& progress = {});

}  // namespace slamdb
