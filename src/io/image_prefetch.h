// Frame images decoded ahead of the tracker: ImagePrefetcher reads a list of
// frames (image files or "FILE#N" video frames, through FrameReader) in a
// thread of its own into a small bounded queue, so a tracker in threaded mode
// never waits for a JPEG or a video frame to decode. ReadFrameImage is the
// same read in the caller's thread (sequential mode).
//
// Thread safety: Next() from one thread; the decoding thread is private.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace slamdb {

class FrameReader;

// A frame's 8-bit grey image, or why it could not be read.
struct FrameImage {
  cv::Mat grey;        // Empty when unreadable.
  std::string error;   // Empty when readable.
  double read_ms = 0;  // Decoding time, in whichever thread decoded it.

  bool readable() const { return error.empty(); }
};

// Reads `path` with `reader` now, timing it.
FrameImage ReadFrameImage(FrameReader* reader, const std::string& path);

class ImagePrefetcher {
 public:
  // Starts decoding `paths` in order, at most `depth` (>= 1) frames ahead of
  // Next(). A path that does not decode gives a FrameImage with its error in
  // its turn; the rest go on.
  ImagePrefetcher(std::vector<std::string> paths, size_t depth);
  // Stops the decoding thread (frames not taken are dropped) and joins it.
  ~ImagePrefetcher();
  ImagePrefetcher(const ImagePrefetcher&) = delete;
  ImagePrefetcher& operator=(const ImagePrefetcher&) = delete;

  // The next frame's image, in the order of `paths`; blocks until it is
  // decoded. Throws (THROW_CHECK) when every path was taken already.
  FrameImage Next();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace slamdb
