// Video files as frame sequences, through OpenCV's FFmpeg backend. Frame N of
// a video (N from 0, in decoding order) is named "FILE#N" wherever a frame's
// image path goes: Dataset::frames, the database's image_path, the COLMAP
// export. FrameReader reads both such names and image files.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace slamdb {

// .mp4 .m4v .mov .avi .mkv .webm (any case).
bool HasVideoExtension(const std::string& path);

// "FILE#N" for frame `index` of video `file`.
std::string VideoFramePath(const std::string& file, int64_t index);

// Splits "FILE#N" into FILE and N when FILE has a video extension and N is a
// decimal number; false for anything else (an image file's path).
bool ParseVideoFramePath(const std::string& path, std::string* file, int64_t* index);
// Whether `path` names a video frame ("FILE#N" as above), not an image file.
bool IsVideoFramePath(const std::string& path);

struct VideoInfo {
  int width = 0;
  int height = 0;
  int64_t frames = 0;         // Decodable frames.
  double container_fps = 0;   // As the container declares it; 0 when it does not.
  // Each frame's presentation time in seconds from the container, or empty
  // when the container's times are not strictly increasing (some H.264
  // files report 0 for the last frames).
  std::vector<double> timestamps;
};

// Decodes every frame of `path` once (about 1-4 ms a frame) for the exact
// frame count and times. Throws InputError naming the file when it cannot be
// opened as a video ("not a video FFmpeg can read"), has no frames, or is
// truncated (fewer frames decode than the container declares). FFmpeg's own
// log lines are silenced (OPENCV_FFMPEG_LOGLEVEL, unless the user set it).
VideoInfo ProbeVideo(const std::string& path);

// Reads frames as 8-bit grey, from image files (ReadGreyImage) and from
// videos ("FILE#N"). A video stays open between calls: reading its frames in
// order decodes each once; going back reopens it. Not thread-safe: one per
// thread.
class FrameReader {
 public:
  FrameReader();
  ~FrameReader();
  FrameReader(const FrameReader&) = delete;
  FrameReader& operator=(const FrameReader&) = delete;

  // False with `error` set (e.g. "no such file", "frame 12 of 10: past the
  // end of the video") when the frame cannot be read.
  bool Read(const std::string& path, cv::Mat* grey, std::string* error);

 private:
  struct OpenVideo;
  std::unique_ptr<OpenVideo> video_;
};

// Writes each frame of `video_file` among `image_paths` ("NAME#N", relative
// to the video's folder, as a run's frames name them) to DIR/NAME#N as a PNG (COLMAP and OpenCV tell the format from
// the bytes, not the name), so that `colmap --image_path DIR` finds the
// frames under the names the database gives them. Image files among them are
// skipped. Returns how many it wrote; throws InputError naming the frame when
// one cannot be read, or the file when it cannot be written.
size_t WriteVideoFramesAsImages(const std::string& video_file,
                                const std::vector<std::string>& image_paths,
                                const std::string& dir);

}  // namespace slamdb
