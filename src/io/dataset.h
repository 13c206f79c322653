// Image sequences. OpenDataset(dir) auto-detects the layout, in this order:
// - "rgb_txt": DIR/rgb.txt ("timestamp path" lines, '#' comments), as TUM
//   RGB-D and ../shared/data; camera from DIR/camera.yaml when present;
// - "euroc": DIR/mav0/cam0/data.csv ("timestamp_ns,filename", images in
//   cam0/data/, camera from cam0/sensor.yaml), or DIR is mav0/ or cam0/;
//   timestamps ns -> s; EuRoC's own ground truth is not converted;
// - "kitti": DIR/image_0/ + DIR/times.txt, images image_0/%06d.png, camera
//   from DIR/calib.txt (P0) when present;
// - "folder": DIR holds images (.png .jpg .jpeg .pgm .ppm .bmp .tif .tiff,
//   any case) sorted by NaturalLess, timestamps i / fps (fps from options,
//   else DIR/camera.yaml, else kAssumedFrameRate and frame_rate_assumed).
// - "video": a video file (io/video.h: .mp4 .m4v .mov .avi .mkv .webm) instead
//   of a folder; root is its folder, frame N's image_path "NAME#N";
//   timestamps from the container, else N / its declared frame rate, else as
//   a folder's (fps from options overrides them); camera from NAME's stem + ".yaml" beside it
//   (clip.mp4 -> clip.yaml), else camera.yaml in its folder. Every frame is
//   decoded once to count them (ProbeVideo).
// In every layout DIR/groundtruth.txt (TUM format) is the ground truth when
// present. Timestamps must be finite and strictly increasing, and every
// listed image must exist (they are not decoded). When the calibration has
// no image size (KITTI), it is taken from the first image.
//
// Errors throw InputError naming the file (and line): missing folder, no
// recognised layout, empty sequence, malformed or non-monotonic timestamps,
// listed image missing, bad camera file, ...
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "io/camera_file.h"

namespace slamdb {

// The frame rate of a plain image folder when nothing gives one.
constexpr double kAssumedFrameRate = 30;

struct DatasetFrame {
  double timestamp = 0;
  std::string image_path;  // Relative to Dataset::root, e.g. "images/1.png".
};

struct DatasetOptions {
  std::optional<double> fps;  // Needed for "folder" without camera.yaml.

  // fps, when set, is finite and positive.
  bool Check() const;
};

struct Dataset {
  std::string root;
  std::string source;  // What was opened, absolute: root, or the video file.
  std::string format;  // "rgb_txt", "euroc", "kitti", "folder", "video"
  std::vector<DatasetFrame> frames;
  std::optional<CameraFile> camera;  // The layout's own calibration, if any.
  std::string camera_path;           // Where it came from.
  std::string groundtruth_path;      // Empty when none.
  bool frame_rate_assumed = false;   // Timestamps at kAssumedFrameRate.

  std::string ImagePath(size_t i) const;  // Absolute (root joined).
};

// Opens the sequence in folder or video file `path` (root becomes the
// folder's absolute path). Requires options.Check(). Thread-safe (no shared
// state).
Dataset OpenDataset(const std::string& path, const DatasetOptions& options = {});

// File-name order with digit runs compared as numbers ("img_9" < "img_10");
// a strict weak ordering.
bool NaturalLess(const std::string& a, const std::string& b);

}  // namespace slamdb
