// Image sequences. OpenDataset(dir) auto-detects the layout:
// - "rgb_txt": DIR/rgb.txt ("timestamp path" lines, '#' comments), as TUM
//   RGB-D and ../shared/data; camera from DIR/camera.yaml when present,
//   ground truth DIR/groundtruth.txt when present;
// - "euroc": DIR/mav0/cam0/data.csv (+ sensor.yaml), or DIR is mav0/ or cam0/;
//   timestamps ns -> s; ground truth not converted;
// - "kitti": DIR/image_0/ + DIR/times.txt (+ DIR/calib.txt);
// - "folder": DIR holds images (.png .jpg .jpeg .pgm .ppm .bmp .tif .tiff)
//   sorted by name, timestamps i / fps (fps from options, else camera.yaml).
//
// Errors throw InputError naming the file: missing folder, no recognised
// layout, malformed or non-monotonic timestamps, listed image missing, ...
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "io/camera_file.h"

namespace slamdb {

struct DatasetFrame {
  double timestamp = 0;
  std::string image_path;  // Relative to Dataset::root (as listed).
};

struct DatasetOptions {
  std::optional<double> fps;  // Needed for "folder" without camera.yaml.
};

struct Dataset {
  std::string root;
  std::string format;  // "rgb_txt", "euroc", "kitti", "folder"
  std::vector<DatasetFrame> frames;
  std::optional<CameraFile> camera;  // The layout's own calibration, if any.
  std::string camera_path;           // Where it came from.
  std::string groundtruth_path;      // Empty when none.

  std::string ImagePath(size_t i) const;  // Absolute (root joined).
};

Dataset OpenDataset(const std::string& dir, const DatasetOptions& options = {});

}  // namespace slamdb
