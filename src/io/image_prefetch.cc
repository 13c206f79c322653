#include "io/image_prefetch.h"

#include <thread>
#include <utility>

#include "io/video.h"
#include "util/check.h"
#include "util/job_queue.h"
#include "util/timer.h"

namespace slamdb {

FrameImage ReadFrameImage(FrameReader* reader, const std::string& path) {
  FrameImage image;
  const Timer timer;
  if (!reader->Read(path, &image.grey, &image.error)) {
    image.grey.release();
    if (image.error.empty()) image.error = "cannot be read";
  }
  image.read_ms = timer.ElapsedMs();
  return image;
}

struct ImagePrefetcher::Impl {
  Impl(std::vector<std::string> frame_paths, size_t depth)
      : paths(std::move(frame_paths)), queue(depth) {
    thread = std::thread([this] { Decode(); });
  }

  ~Impl() {
    queue.Stop();
    thread.join();
  }

  // The decoding thread: one FrameReader of its own (they are not
  // thread-safe), frames in order, until the end or Stop().
  void Decode() {
    FrameReader reader;
    for (const std::string& path : paths) {
      if (!queue.Push(ReadFrameImage(&reader, path))) return;
    }
  }

  const std::vector<std::string> paths;
  size_t taken = 0;
  JobQueue<FrameImage> queue;
  std::thread thread;
};

ImagePrefetcher::ImagePrefetcher(std::vector<std::string> paths, size_t depth) {
  THROW_CHECK_GT(depth, 0u);
  impl_ = std::make_unique<Impl>(std::move(paths), depth);
}

ImagePrefetcher::~ImagePrefetcher() = default;

FrameImage ImagePrefetcher::Next() {
  THROW_CHECK_LT(impl_->taken, impl_->paths.size());
  std::optional<FrameImage> image = impl_->queue.Pop();
  THROW_CHECK(image.has_value());
  ++impl_->taken;
  return std::move(*image);
}

}  // namespace slamdb
