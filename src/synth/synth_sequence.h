// slamdb_synth's product: a rendered sequence of the room scene in the
// ../shared/data layout (rgb.txt, images/NNNNNN.png, camera.yaml,
// groundtruth.txt with exact world_from_cam poses, README.txt).
#pragma once

#include <cstdint>
#include <string>

#include "geometry/camera.h"
#include "synth/progress.h"

namespace slamdb {

struct SynthSequenceOptions {
  int frames = 300;
  int width = 640;
  int height = 480;
  double fps = 30;
  // Render through radtan distortion (k1 -0.25, k2 0.06, p1 2e-4, p2 -1e-4).
  bool distortion = false;
  uint64_t seed = 0;  // Scene textures.
  // The camera path: RoomCameraPose (false), or RoomLoopPose with one lap
  // every loop_period_s seconds (true).
  bool loop = false;
  double loop_period_s = 25;

  bool Check() const;
  // What is wrong, empty when Check() holds.
  std::string Problem() const;
};

// The sequence's camera: fx = fy = 0.8 * width, principal point at the
// image centre (pixel centres at integer coordinates).
Camera SynthCamera(const SynthSequenceOptions& options);

// Frame i's timestamp: i / fps rounded to the microsecond.
double SynthTimestamp(const SynthSequenceOptions& options, int i);

// Renders and writes the sequence into `out_dir` atomically (see
// ScopedOutput): throws InputError when `out_dir` exists and not
// `overwrite`, or the parent folder is missing. `command_line` goes into
// README.txt.
void WriteSynthSequence(const SynthSequenceOptions& options,
                        const std::string& out_dir, bool overwrite,
                        const std::string& command_line,
                        const ProgressCallback& progress = {});

}  // namespace slamdb
