#include "io/dataset.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <sstream>

#include "io/image.h"
#include "io/video.h"
#include "util/check.h"
#include "util/output_path.h"
#include "util/string_util.h"
#include "util/yaml.h"

namespace fs = std::filesystem;

namespace slamdb {

namespace {

constexpr const char* kImageExtensions[] = {".png", ".jpg", ".jpeg", ".pgm",
                                            ".ppm", ".bmp", ".tif",  ".tiff"};

bool HasImageExtension(const std::string& name) {
  const std::string lower = ToLower(name);
  for (const char* ext : kImageExtensions) {
    if (EndsWith(lower, ext)) return true;
  }
  return false;
}

bool IsDigit(char c) { return c >= '0' && c <= '9'; }

// Shortest text that reads back as the same double.
std::string FormatDouble(double v) {
  char buf[64];
  const auto result = std::to_chars(buf, buf + sizeof(buf), v);
  THROW_CHECK(result.ec == std::errc());
  return std::string(buf, result.ptr);
}

// Calls f(line_number, trimmed_line) for each line that is not blank and not
// a '#' comment.
void ForEachDataLine(const std::string& path,
                     const std::function<void(int, const std::string&)>& f) {
  const std::string text = ReadFileToString(path);
  std::istringstream in(text);
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const std::string t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    f(line_number, t);
  }
}

std::string Where(const std::string& path, int line_number) {
  return path + ":" + std::to_string(line_number) + ": ";
}

// Appends a frame after checking that its image exists and its timestamp
// follows the previous frame's. `where` is "FILE:LINE: ".
void AddFrame(const std::string& where, double timestamp,
              const std::string& image_path, Dataset* dataset) {
  if (!dataset->frames.empty() &&
      !(timestamp > dataset->frames.back().timestamp)) {
    throw InputError(where + "timestamp " + FormatDouble(timestamp) +
                     " is not after the previous frame's (" +
                     FormatDouble(dataset->frames.back().timestamp) + ")");
  }
  const std::string full = JoinPath(dataset->root, image_path);
  if (!IsRegularFile(full)) {
    throw InputError(
        where + "image " + QuoteForMessage(image_path) +
        (PathExists(full) ? " is not a file: " : " does not exist: ") + full);
  }
  dataset->frames.push_back({timestamp, image_path});
}

void ReadRgbTxt(const std::string& path, Dataset* dataset) {
  ForEachDataLine(path, [&](int line_number, const std::string& line) {
    const std::string where = Where(path, line_number);
    const std::vector<std::string> fields = SplitFields(line, " \t\r");
    if (fields.size() != 2) {
      throw InputError(where + "expected 'timestamp path', got " +
                       std::to_string(fields.size()) + " fields");
    }
    const std::optional<double> timestamp = ParseFiniteDouble(fields[0]);
    if (!timestamp) {
      throw InputError(where + "timestamp: expected a finite number, got " +
                       QuoteForMessage(fields[0]));
    }
    AddFrame(where, *timestamp, fields[1], dataset);
  });
}

// EuRoC cam0/data.csv: "timestamp_ns,filename" rows, images in cam0/data/.
// `cam_prefix` is the cam0 folder relative to the root ("" or "cam0/" ...).
void ReadEurocCsv(const std::string& path, const std::string& cam_prefix,
                  Dataset* dataset) {
  long long previous_ns = -1;
  ForEachDataLine(path, [&](int line_number, const std::string& line) {
    const std::string where = Where(path, line_number);
    const size_t comma = line.find(',');
    if (comma == std::string::npos ||
        line.find(',', comma + 1) != std::string::npos) {
      throw InputError(where + "expected 'timestamp_ns,filename', got " +
                       QuoteForMessage(line));
    }
    const std::string stamp = Trim(line.substr(0, comma));
    const std::string name = Trim(line.substr(comma + 1));
    const std::optional<long long> ns = ParseInt(stamp);
    if (!ns || *ns < 0) {
      throw InputError(where +
                       "timestamp: expected nanoseconds (a "
                       "non-negative integer), got " +
                       QuoteForMessage(stamp));
    }
    if (name.empty()) throw InputError(where + "empty file name");
    if (*ns <= previous_ns) {
      throw InputError(where + "timestamp " + stamp +
                       " is not after the previous frame's (" +
                       std::to_string(previous_ns) + ")");
    }
    previous_ns = *ns;
    // Whole seconds and the rest separately: one rounding only.
    const double seconds = static_cast<double>(*ns / 1000000000) +
                           static_cast<double>(*ns % 1000000000) * 1e-9;
    AddFrame(where, seconds, cam_prefix + "data/" + name, dataset);
  });
}

// KITTI odometry: times.txt (seconds, one per line) and image_0/%06d.png.
void ReadKittiTimes(const std::string& path, Dataset* dataset) {
  ForEachDataLine(path, [&](int line_number, const std::string& line) {
    const std::string where = Where(path, line_number);
    const std::optional<double> timestamp = ParseFiniteDouble(line);
    if (!timestamp) {
      throw InputError(where + "expected a timestamp in seconds, got " +
                       QuoteForMessage(line));
    }
    char name[64];
    std::snprintf(name, sizeof(name), "image_0/%06zu.png",
                  dataset->frames.size());
    AddFrame(where, *timestamp, name, dataset);
  });
}

void ReadImageFolder(const DatasetOptions& options, Dataset* dataset) {
  std::vector<std::string> names;
  std::error_code ec;
  for (fs::directory_iterator it(dataset->root, ec), end; !ec && it != end;
       it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (HasImageExtension(name) && IsRegularFile(it->path().string())) {
      names.push_back(name);
    }
  }
  if (ec) {
    throw InputError(dataset->root +
                     ": cannot list the folder: " + ec.message());
  }
  std::sort(names.begin(), names.end(), NaturalLess);
  std::optional<double> fps = options.fps;
  if (!fps && dataset->camera) fps = dataset->camera->fps;
  if (!fps) {
    fps = kAssumedFrameRate;
    dataset->frame_rate_assumed = true;
  }
  for (size_t i = 0; i < names.size(); ++i) {
    dataset->frames.push_back({static_cast<double>(i) / *fps, names[i]});
  }
}

bool FolderHasImages(const std::string& dir) {
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end;
       it.increment(ec)) {
    if (HasImageExtension(it->path().filename().string())) return true;
  }
  return false;
}

void LoadCameraIfPresent(const std::string& path, Dataset* dataset) {
  if (!IsRegularFile(path)) return;
  dataset->camera = LoadCameraFile(path);
  dataset->camera_path = path;
}

// The video's frames; camera from STEM.yaml or camera.yaml beside it.
void ReadVideo(const std::string& file, const DatasetOptions& options, Dataset* dataset) {
  const fs::path path(file);
  LoadCameraIfPresent(JoinPath(dataset->root, path.stem().string() + ".yaml"), dataset);
  if (!dataset->camera) LoadCameraIfPresent(JoinPath(dataset->root, "camera.yaml"), dataset);
  const VideoInfo video = ProbeVideo(file);
  std::optional<double> fps = options.fps;
  if (!fps && video.timestamps.empty()) {
    if (video.container_fps > 0) {
      fps = video.container_fps;
    } else if (dataset->camera && dataset->camera->fps) {
      fps = dataset->camera->fps;
    } else {
      fps = kAssumedFrameRate;
      dataset->frame_rate_assumed = true;
    }
  }
  const std::string name = path.filename().string();
  for (int64_t i = 0; i < video.frames; ++i) {
    const double t = fps ? static_cast<double>(i) / *fps : video.timestamps[i];
    dataset->frames.push_back({t, VideoFramePath(name, i)});
  }
}

Dataset OpenVideoDataset(const fs::path& file, const DatasetOptions& options) {
  Dataset dataset;
  dataset.format = "video";
  dataset.source = file.string();
  dataset.root = file.parent_path().string();
  ReadVideo(dataset.source, options, &dataset);
  return dataset;
}

}  // namespace

bool DatasetOptions::Check() const {
  return !fps || (std::isfinite(*fps) && *fps > 0);
}

bool NaturalLess(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (IsDigit(a[i]) && IsDigit(b[j])) {
      size_t i_end = i, j_end = j;
      while (i_end < a.size() && IsDigit(a[i_end])) ++i_end;
      while (j_end < b.size() && IsDigit(b[j_end])) ++j_end;
      // Compare the numbers' values: without leading zeros, the shorter run
      // is smaller, equal lengths compare as text.
      while (i + 1 < i_end && a[i] == '0') ++i;
      while (j + 1 < j_end && b[j] == '0') ++j;
      if (i_end - i != j_end - j) return i_end - i < j_end - j;
      const int c = a.compare(i, i_end - i, b, j, j_end - j);
      if (c != 0) return c < 0;
      i = i_end;
      j = j_end;
    } else {
      if (a[i] != b[j]) {
        return static_cast<unsigned char>(a[i]) <
               static_cast<unsigned char>(b[j]);
      }
      ++i;
      ++j;
    }
  }
  if ((i < a.size()) != (j < b.size())) return j < b.size();
  return a < b;  // Equal up to leading zeros ("01" vs "1").
}

std::string Dataset::ImagePath(size_t i) const {
  THROW_CHECK_LT(i, frames.size());
  return JoinPath(root, frames[i].image_path);
}

Dataset OpenDataset(const std::string& dir, const DatasetOptions& options) {
  THROW_CHECK(options.Check());
  if (!PathExists(dir)) throw InputError(dir + ": no such folder or video file");
  std::error_code ec;
  fs::path root = fs::absolute(dir, ec).lexically_normal();
  if (ec) throw InputError(dir + ": cannot resolve the path: " + ec.message());
  if (IsRegularFile(dir) && HasVideoExtension(dir)) return OpenVideoDataset(root, options);
  if (!IsDirectory(dir)) {
    throw InputError(dir + ": not a folder, nor a video file (.mp4 .m4v .mov .avi .mkv .webm)");
  }
  Dataset dataset;
  if (root.filename().empty() && root.has_parent_path() &&
      root != root.root_path()) {
    root = root.parent_path();  // Drop a trailing '/'.
  }
  dataset.root = root.string();
  dataset.source = dataset.root;
  const std::string& r = dataset.root;
  std::string index_path;  // The file that lists the frames.

  const std::string rgb_txt = JoinPath(r, "rgb.txt");
  std::string euroc_prefix;
  bool euroc = false;
  for (const char* prefix : {"mav0/cam0/", "cam0/", ""}) {
    if (IsRegularFile(JoinPath(r, std::string(prefix) + "data.csv"))) {
      euroc_prefix = prefix;
      euroc = true;
      break;
    }
  }
  if (IsRegularFile(rgb_txt)) {
    dataset.format = "rgb_txt";
    index_path = rgb_txt;
    LoadCameraIfPresent(JoinPath(r, "camera.yaml"), &dataset);
    ReadRgbTxt(rgb_txt, &dataset);
  } else if (euroc) {
    dataset.format = "euroc";
    index_path = JoinPath(r, euroc_prefix + "data.csv");
    LoadCameraIfPresent(JoinPath(r, euroc_prefix + "sensor.yaml"), &dataset);
    ReadEurocCsv(index_path, euroc_prefix, &dataset);
  } else if (IsRegularFile(JoinPath(r, "times.txt")) &&
             IsDirectory(JoinPath(r, "image_0"))) {
    dataset.format = "kitti";
    index_path = JoinPath(r, "times.txt");
    LoadCameraIfPresent(JoinPath(r, "calib.txt"), &dataset);
    ReadKittiTimes(index_path, &dataset);
  } else if (FolderHasImages(r)) {
    dataset.format = "folder";
    LoadCameraIfPresent(JoinPath(r, "camera.yaml"), &dataset);
    ReadImageFolder(options, &dataset);
  } else {
    throw InputError(dir +
                     ": no recognised dataset layout (expected rgb.txt, "
                     "mav0/cam0/data.csv, times.txt with image_0/, or image "
                     "files)");
  }
  if (dataset.frames.empty()) {
    throw InputError(dataset.format == "folder"
                         ? r + ": no image files (empty sequence)"
                         : index_path + ": no frames (empty sequence in " + r +
                               ")");
  }

  if (dataset.camera && dataset.camera->camera.width == 0 &&
      dataset.camera->camera.height == 0) {
    // The calibration has no image size (KITTI calib.txt): take the first
    // image's.
    cv::Mat image;
    std::string error;
    if (!ReadGreyImage(dataset.ImagePath(0), &image, &error)) {
      throw InputError(dataset.ImagePath(0) + ": " + error +
                       " (needed for the image size, which " +
                       dataset.camera_path + " does not give)");
    }
    dataset.camera->camera.width = image.cols;
    dataset.camera->camera.height = image.rows;
  }

  const std::string groundtruth = JoinPath(r, "groundtruth.txt");
  if (IsRegularFile(groundtruth)) dataset.groundtruth_path = groundtruth;
  return dataset;
}

}  // namespace slamdb
