#include "io/video.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "io/image.h"
#include "util/check.h"
#include "util/output_path.h"
#include "util/string_util.h"

namespace slamdb {

namespace {

constexpr const char* kVideoExtensions[] = {".mp4", ".m4v", ".mov", ".avi", ".mkv", ".webm"};

// FFmpeg prints decoder complaints ("moov atom not found", "overread 8") on
// stderr; the tools report the problem in one line of their own instead.
// OpenCV reads the variable when its FFmpeg backend starts; a user's own
// setting wins.
void QuietFfmpeg() { setenv("OPENCV_FFMPEG_LOGLEVEL", "-8", /*overwrite=*/0); }

bool OpenCapture(const std::string& path, cv::VideoCapture* capture) {
  QuietFfmpeg();
  try {
    return capture->open(path, cv::CAP_FFMPEG) && capture->isOpened();
  } catch (const cv::Exception&) {
    return false;
  }
}

bool ToGrey(const cv::Mat& frame, cv::Mat* grey) {
  if (frame.empty() || frame.depth() != CV_8U) return false;
  switch (frame.channels()) {
    case 1:
      *grey = frame.clone();
      return true;
    case 3:
      cv::cvtColor(frame, *grey, cv::COLOR_BGR2GRAY);
      return true;
    case 4:
      cv::cvtColor(frame, *grey, cv::COLOR_BGRA2GRAY);
      return true;
    default:
      return false;
  }
}

}  // namespace

bool HasVideoExtension(const std::string& path) {
  const std::string lower = ToLower(path);
  for (const char* ext : kVideoExtensions) {
    if (EndsWith(lower, ext)) return true;
  }
  return false;
}

std::string VideoFramePath(const std::string& file, int64_t index) {
  return file + "#" + std::to_string(index);
}

bool ParseVideoFramePath(const std::string& path, std::string* file, int64_t* index) {
  const size_t hash = path.rfind('#');
  if (hash == std::string::npos || hash + 1 == path.size() || hash + 19 < path.size()) {
    return false;
  }
  int64_t n = 0;
  for (size_t i = hash + 1; i < path.size(); ++i) {
    if (path[i] < '0' || path[i] > '9') return false;
    n = n * 10 + (path[i] - '0');
  }
  const std::string f = path.substr(0, hash);
  if (!HasVideoExtension(f)) return false;
  *file = f;
  *index = n;
  return true;
}

bool IsVideoFramePath(const std::string& path) {
  std::string file;
  int64_t index = 0;
  return ParseVideoFramePath(path, &file, &index);
}

VideoInfo ProbeVideo(const std::string& path) {
  if (!PathExists(path)) throw InputError(path + ": no such file");
  if (!IsRegularFile(path)) throw InputError(path + ": not a file");
  cv::VideoCapture capture;
  if (!OpenCapture(path, &capture)) {
    throw InputError(path + ": not a video FFmpeg can read (unknown format, or truncated)");
  }
  VideoInfo info;
  info.container_fps = capture.get(cv::CAP_PROP_FPS);
  if (!(info.container_fps > 0 && info.container_fps < 1e4)) info.container_fps = 0;
  const double declared = capture.get(cv::CAP_PROP_FRAME_COUNT);
  bool increasing = true;
  cv::Mat frame;
  while (capture.read(frame)) {
    if (info.frames == 0) {
      info.width = frame.cols;
      info.height = frame.rows;
    } else if (frame.cols != info.width || frame.rows != info.height) {
      throw InputError(path + ": frame " + std::to_string(info.frames) + " is " +
                       std::to_string(frame.cols) + "x" + std::to_string(frame.rows) +
                       ", frame 0 " + std::to_string(info.width) + "x" +
                       std::to_string(info.height));
    }
    const double t = capture.get(cv::CAP_PROP_POS_MSEC) / 1000.0;
    if (!info.timestamps.empty() && !(t > info.timestamps.back())) increasing = false;
    info.timestamps.push_back(t);
    ++info.frames;
  }
  if (info.frames == 0) throw InputError(path + ": no frame decodes (empty or corrupt video)");
  if (declared > 0 && static_cast<double>(info.frames) < declared) {
    throw InputError(path + ": truncated or corrupt video: " + std::to_string(info.frames) +
                     " of the " + std::to_string(static_cast<int64_t>(declared)) +
                     " frames it declares decode");
  }
  if (!increasing) info.timestamps.clear();
  return info;
}

struct FrameReader::OpenVideo {
  std::string file;
  cv::VideoCapture capture;
  int64_t next = 0;  // The frame the next read() returns.
};

FrameReader::FrameReader() = default;
FrameReader::~FrameReader() = default;

bool FrameReader::Read(const std::string& path, cv::Mat* grey, std::string* error) {
  std::string file;
  int64_t index = 0;
  if (!ParseVideoFramePath(path, &file, &index)) return ReadGreyImage(path, grey, error);
  const auto fail = [&](const std::string& reason) {
    video_.reset();  // The capture's position is unknown now.
    if (error != nullptr) *error = reason;
    return false;
  };
  if (!video_ || video_->file != file || index < video_->next) {
    video_ = std::make_unique<OpenVideo>();
    if (!OpenCapture(file, &video_->capture)) {
      return fail(PathExists(file) ? "not a video FFmpeg can read" : "no such file");
    }
    video_->file = file;
  }
  cv::Mat frame;
  for (; video_->next < index; ++video_->next) {
    if (!video_->capture.grab()) {
      return fail("frame " + std::to_string(index) + " is past the end of the video (" +
                  std::to_string(video_->next) + " frames)");
    }
  }
  if (!video_->capture.read(frame)) {
    return fail("frame " + std::to_string(index) + " does not decode (past the end of the "
                "video, or corrupt)");
  }
  ++video_->next;
  if (!ToGrey(frame, grey)) return fail("frame " + std::to_string(index) + ": unsupported pixel type");
  if (error != nullptr) error->clear();
  return true;
}

size_t WriteVideoFramesAsImages(const std::string& video_file,
                                const std::vector<std::string>& image_paths,
                                const std::string& dir) {
  const std::string root = std::filesystem::path(video_file).parent_path().string();
  FrameReader reader;
  size_t written = 0;
  for (const std::string& name : image_paths) {
    std::string file;
    int64_t index = 0;
    if (!ParseVideoFramePath(name, &file, &index)) continue;
    const std::string source = JoinPath(root, name);
    cv::Mat grey;
    std::string error;
    if (!reader.Read(source, &grey, &error)) throw InputError(source + ": " + error);
    std::vector<uchar> png;
    THROW_CHECK(cv::imencode(".png", grey, png));
    const std::string out = JoinPath(dir, name);
    std::ofstream stream(out, std::ios::binary);
    stream.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
    if (!stream) throw InputError(out + ": cannot be written");
    ++written;
  }
  return written;
}

}  // namespace slamdb
