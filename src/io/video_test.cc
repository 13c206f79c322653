#include "io/video.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "io/dataset.h"
#include "io/io_test_util.h"
#include "util/check.h"

namespace slamdb {
namespace {

using ::testing::HasSubstr;
using testing_util::InputErrorOf;
using testing_util::TempDir;

// Frame i of the test videos: a grey ramp whose level says i (step 8), so a
// decoded frame tells which one it is despite the codec's loss.
cv::Mat TestFrame(int i, int width = 64, int height = 48) {
  cv::Mat bgr(height, width, CV_8UC3, cv::Scalar::all(16 + 8 * i));
  cv::rectangle(bgr, cv::Rect(4, 4, 8, 8), cv::Scalar::all(255), cv::FILLED);
  return bgr;
}

// Writes `frames` test frames at `fps` with codec `fourcc` to `path`.
void WriteVideo(const std::string& path, const char* fourcc, int frames, double fps = 10) {
  cv::VideoWriter writer(path, cv::CAP_FFMPEG,
                         cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]),
                         fps, cv::Size(64, 48), /*isColor=*/true);
  ASSERT_TRUE(writer.isOpened()) << path << " " << fourcc;
  for (int i = 0; i < frames; ++i) writer.write(TestFrame(i));
}

// The frame number a decoded test frame shows.
int LevelOf(const cv::Mat& grey) {
  return static_cast<int>(std::lround((grey.at<uint8_t>(40, 40) - 16) / 8.0));
}

TEST(VideoFramePath, RoundTripsAndRefusesOtherNames) {
  std::string file;
  int64_t index = -1;
  ASSERT_TRUE(ParseVideoFramePath(VideoFramePath("dir/clip.MP4", 12), &file, &index));
  EXPECT_EQ(file, "dir/clip.MP4");
  EXPECT_EQ(index, 12);
  EXPECT_FALSE(ParseVideoFramePath("images/1.png", &file, &index));
  EXPECT_FALSE(ParseVideoFramePath("clip.mp4", &file, &index));
  EXPECT_FALSE(ParseVideoFramePath("clip.mp4#", &file, &index));
  EXPECT_FALSE(ParseVideoFramePath("clip.mp4#1a", &file, &index));
  EXPECT_FALSE(ParseVideoFramePath("frame#3.png", &file, &index));
  EXPECT_FALSE(ParseVideoFramePath("notes.txt#3", &file, &index));
  EXPECT_TRUE(HasVideoExtension("a.mkv"));
  EXPECT_FALSE(HasVideoExtension("a.png"));
}

TEST(ProbeVideo, CountsFramesAndReadsTheirTimes) {
  TempDir dir;
  for (const auto& [name, fourcc] : {std::pair<const char*, const char*>{"a.mp4", "mp4v"},
                                     {"b.avi", "MJPG"},
                                     {"c.mkv", "XVID"}}) {
    SCOPED_TRACE(name);
    WriteVideo(dir.Path(name), fourcc, 12, 10);
    const VideoInfo info = ProbeVideo(dir.Path(name));
    EXPECT_EQ(info.frames, 12);
    EXPECT_EQ(info.width, 64);
    EXPECT_EQ(info.height, 48);
    EXPECT_DOUBLE_EQ(info.container_fps, 10);
    ASSERT_EQ(info.timestamps.size(), 12u);
    EXPECT_NEAR(info.timestamps[0], 0, 1e-3);
    EXPECT_NEAR(info.timestamps[11], 1.1, 1e-3);  // mkv keeps milliseconds.
  }
}

TEST(ProbeVideo, RefusesWhatIsNoVideoAndTruncatedVideos) {
  TempDir dir;
  const std::string text = dir.Write("notes.mp4", "not a video\n");
  EXPECT_EQ(InputErrorOf([&] { ProbeVideo(text); }),
            text + ": not a video FFmpeg can read (unknown format, or truncated)");
  EXPECT_EQ(InputErrorOf([&] { ProbeVideo(dir.Path("none.mp4")); }),
            dir.Path("none.mp4") + ": no such file");
  // A cut MP4 loses its index (moov, written last); a cut AVI or MKV still
  // opens and declares more frames than decode.
  for (const auto& [name, fourcc] : {std::pair<const char*, const char*>{"a.mp4", "mp4v"},
                                     {"b.avi", "MJPG"},
                                     {"c.mkv", "XVID"}}) {
    SCOPED_TRACE(name);
    const std::string whole = dir.Path(name);
    WriteVideo(whole, fourcc, 30);
    const std::string cut = dir.Path(std::string("cut_") + name);
    const auto size = std::filesystem::file_size(whole);
    std::ifstream in(whole, std::ios::binary);
    std::string bytes(size / 2, '\0');
    in.read(&bytes[0], static_cast<std::streamsize>(bytes.size()));
    std::ofstream(cut, std::ios::binary) << bytes;
    const std::string message = InputErrorOf([&] { ProbeVideo(cut); });
    EXPECT_EQ(message.rfind(cut + ": ", 0), 0u) << message;
    EXPECT_THAT(message, ::testing::AnyOf(HasSubstr("truncated"), HasSubstr("not a video")));
  }
}

TEST(FrameReader, ReadsVideoFramesInAnyOrderAndImages) {
  TempDir dir;
  const std::string video = dir.Path("clip.avi");
  WriteVideo(video, "MJPG", 10);
  FrameReader reader;
  cv::Mat grey;
  std::string error;
  for (int i : {0, 1, 2, 5, 9, 3, 3, 0}) {
    ASSERT_TRUE(reader.Read(VideoFramePath(video, i), &grey, &error)) << i << ": " << error;
    EXPECT_EQ(grey.type(), CV_8UC1);
    EXPECT_EQ(LevelOf(grey), i);
  }
  EXPECT_FALSE(reader.Read(VideoFramePath(video, 10), &grey, &error));
  EXPECT_THAT(error, HasSubstr("past the end"));
  // Still usable after a failure, and for image files.
  ASSERT_TRUE(reader.Read(VideoFramePath(video, 4), &grey, &error)) << error;
  EXPECT_EQ(LevelOf(grey), 4);
  EXPECT_FALSE(reader.Read(dir.Path("none.png"), &grey, &error));
  EXPECT_EQ(error, "no such file");
  EXPECT_FALSE(reader.Read(VideoFramePath(dir.Path("none.avi"), 0), &grey, &error));
  EXPECT_EQ(error, "no such file");
}

TEST(OpenDataset, VideoFile) {
  TempDir dir;
  WriteVideo(dir.Path("clip.mp4"), "mp4v", 8, 10);
  const Dataset plain = OpenDataset(dir.Path("clip.mp4"));
  EXPECT_EQ(plain.format, "video");
  EXPECT_EQ(plain.root, std::filesystem::path(dir.path()).lexically_normal().string());
  EXPECT_EQ(plain.source, plain.root + "/clip.mp4");
  ASSERT_EQ(plain.frames.size(), 8u);
  EXPECT_EQ(plain.frames[3].image_path, "clip.mp4#3");
  EXPECT_NEAR(plain.frames[3].timestamp, 0.3, 1e-6);
  EXPECT_EQ(plain.ImagePath(3), plain.root + "/clip.mp4#3");
  EXPECT_FALSE(plain.camera);

  // --fps wins over the container; the camera beside the video, by its stem
  // first.
  dir.Write("camera.yaml", "width: 64\nheight: 48\nfx: 50\nfy: 50\ncx: 32\ncy: 24\n");
  dir.Write("clip.yaml", "width: 64\nheight: 48\nfx: 60\nfy: 60\ncx: 32\ncy: 24\n");
  DatasetOptions options;
  options.fps = 4;
  const Dataset d = OpenDataset(dir.Path("clip.mp4"), options);
  EXPECT_DOUBLE_EQ(d.frames[2].timestamp, 0.5);
  ASSERT_TRUE(d.camera);
  EXPECT_EQ(d.camera_path, d.root + "/clip.yaml");
  EXPECT_EQ(d.camera->camera.fx, 60);
  std::filesystem::remove(dir.Path("clip.yaml"));
  EXPECT_EQ(OpenDataset(dir.Path("clip.mp4")).camera_path, d.root + "/camera.yaml");
}

}  // namespace
}  // namespace slamdb
