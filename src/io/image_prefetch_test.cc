#include "io/image_prefetch.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "io/io_test_util.h"
#include "io/video.h"

namespace slamdb {
namespace {

using testing_util::TempDir;

// Writes `count` 16x8 PNG images whose pixels all hold their index (x 10).
std::vector<std::string> WriteImages(const TempDir& dir, int count) {
  std::vector<std::string> paths;
  for (int i = 0; i < count; ++i) {
    paths.push_back(dir.Path("img_" + std::to_string(i) + ".png"));
    cv::imwrite(paths.back(), cv::Mat(8, 16, CV_8UC1, cv::Scalar(10 * i)));
  }
  return paths;
}

TEST(ImagePrefetcher, GivesEveryFrameInOrderAsADirectReadDoes) {
  TempDir dir;
  const std::vector<std::string> paths = WriteImages(dir, 12);
  ImagePrefetcher prefetcher(paths, 3);
  FrameReader reader;
  for (const std::string& path : paths) {
    const FrameImage ahead = prefetcher.Next();
    const FrameImage now = ReadFrameImage(&reader, path);
    ASSERT_TRUE(ahead.readable()) << path << ": " << ahead.error;
    ASSERT_EQ(ahead.grey.size(), now.grey.size());
    EXPECT_EQ(cv::norm(ahead.grey, now.grey, cv::NORM_INF), 0) << path;
    EXPECT_GE(ahead.read_ms, 0);
  }
  EXPECT_ANY_THROW(prefetcher.Next());  // Past the last path.
}

TEST(ImagePrefetcher, AnUnreadableFrameTakesItsTurnAndTheRestGoOn) {
  TempDir dir;
  std::vector<std::string> paths = WriteImages(dir, 4);
  paths.insert(paths.begin() + 2, dir.Path("missing.png"));
  paths.insert(paths.begin() + 3, dir.Write("text.png", "not an image"));
  ImagePrefetcher prefetcher(paths, 1);
  std::vector<std::string> errors;
  std::vector<double> levels;
  for (size_t i = 0; i < paths.size(); ++i) {
    const FrameImage image = prefetcher.Next();
    errors.push_back(image.error);
    levels.push_back(image.readable() ? image.grey.at<uint8_t>(0, 0) : -1);
    EXPECT_EQ(image.readable(), !image.grey.empty());
  }
  EXPECT_EQ(errors[2], "no such file");
  EXPECT_FALSE(errors[3].empty());
  EXPECT_EQ(levels, (std::vector<double>{0, 10, -1, -1, 20, 30}));
}

TEST(ImagePrefetcher, StopsWithoutHangingWhenFramesAreLeftUntaken) {
  TempDir dir;
  const std::vector<std::string> paths = WriteImages(dir, 20);
  {
    ImagePrefetcher prefetcher(paths, 2);
    EXPECT_TRUE(prefetcher.Next().readable());
  }  // The decoding thread waits on a full queue here; the destructor stops it.
  ImagePrefetcher untouched(paths, 1);
}

}  // namespace
}  // namespace slamdb
