#include "io/dataset.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "io/image.h"
#include "io/io_test_util.h"
#include "util/check.h"

namespace slamdb {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;
using testing_util::InputErrorOf;
using testing_util::TempDir;

// Writes a small grey PNG of the given size whose pixels all equal `value`.
void WriteImage(const TempDir& dir, const std::string& relative, int value,
                int width = 8, int height = 6) {
  std::filesystem::create_directories(
      std::filesystem::path(dir.Path(relative)).parent_path());
  ASSERT_TRUE(cv::imwrite(dir.Path(relative),
                          cv::Mat(height, width, CV_8UC1, cv::Scalar(value))));
}

const char kCameraYaml[] =
    "width: 8\nheight: 6\nfx: 10\nfy: 10\ncx: 4\ncy: 3\nfps: 25\n";

TEST(OpenDataset, RgbTxt) {
  TempDir dir;
  for (int i = 0; i < 3; ++i)
    WriteImage(dir, "rgb/" + std::to_string(i) + ".png", i);
  dir.Write("rgb.txt",
            "# color images\n"
            "# timestamp filename\n"
            "1305031102.175304 rgb/0.png\n"
            "\n"
            "1305031102.211214\trgb/1.png\r\n"
            "1305031102.243211 rgb/2.png\n");
  dir.Write("camera.yaml", kCameraYaml);
  dir.Write("groundtruth.txt", "1305031102.1 0 0 0 0 0 0 1\n");
  const Dataset d = OpenDataset(dir.path() + "/");
  EXPECT_EQ(d.format, "rgb_txt");
  EXPECT_EQ(d.root, std::filesystem::absolute(dir.path()).string());
  ASSERT_EQ(d.frames.size(), 3u);
  EXPECT_EQ(d.frames[1].timestamp, 1305031102.211214);
  EXPECT_EQ(d.frames[1].image_path, "rgb/1.png");
  EXPECT_EQ(d.ImagePath(2), d.root + "/rgb/2.png");
  ASSERT_TRUE(d.camera.has_value());
  EXPECT_EQ(d.camera->camera.fx, 10);
  EXPECT_EQ(d.camera->fps, 25);
  EXPECT_EQ(d.camera_path, d.root + "/camera.yaml");
  EXPECT_EQ(d.groundtruth_path, d.root + "/groundtruth.txt");
  EXPECT_THROW(d.ImagePath(3), CheckError);
  cv::Mat image;
  std::string error;
  ASSERT_TRUE(ReadGreyImage(d.ImagePath(2), &image, &error)) << error;
  EXPECT_EQ(image.at<uint8_t>(0, 0), 2);
}

TEST(OpenDataset, RgbTxtErrorsNameFileAndLine) {
  TempDir dir;
  WriteImage(dir, "a.png", 0);
  WriteImage(dir, "b.png", 1);
  std::filesystem::create_directory(dir.Path("folder.png"));
  const std::string rgb = dir.Path("rgb.txt");
  auto error_of = [&](const std::string& text) {
    dir.Write("rgb.txt", text);
    return InputErrorOf([&] { OpenDataset(dir.path()); });
  };
  EXPECT_EQ(error_of("# t path\n1.0 a.png\n1.0 b.png\n"),
            rgb + ":3: timestamp 1 is not after the previous frame's (1)");
  EXPECT_EQ(error_of("2.0 a.png\n1.5 b.png\n"),
            rgb + ":2: timestamp 1.5 is not after the previous frame's (2)");
  EXPECT_EQ(error_of("nan a.png\n"),
            rgb + ":1: timestamp: expected a finite number, got 'nan'");
  EXPECT_EQ(error_of("1.0 a.png\nabc b.png\n"),
            rgb + ":2: timestamp: expected a finite number, got 'abc'");
  EXPECT_EQ(error_of("1.0 a.png extra\n"),
            rgb + ":1: expected 'timestamp path', got 3 fields");
  EXPECT_EQ(error_of("1.0 a.png\n2.0 missing.png\n"),
            rgb + ":2: image 'missing.png' does not exist: " +
                dir.Path("missing.png"));
  EXPECT_EQ(
      error_of("1.0 folder.png\n"),
      rgb + ":1: image 'folder.png' is not a file: " + dir.Path("folder.png"));
  EXPECT_EQ(error_of("# nothing\n"),
            rgb + ": no frames (empty sequence in " + dir.path() + ")");
  // A bad camera.yaml is reported with its own name.
  dir.Write("camera.yaml",
            "width: 8\nheight: 6\nfx: abc\nfy: 10\ncx: 4\ncy: 3\n");
  EXPECT_EQ(error_of("1.0 a.png\n"),
            dir.Path("camera.yaml") + ":3: fx: expected a number, got 'abc'");
}

// EuRoC: mav0/cam0/data.csv with nanosecond stamps, opened from the top,
// from mav0/ and from cam0/.
TEST(OpenDataset, EuRoC) {
  TempDir dir;
  const std::string cam0 = "mav0/cam0/";
  WriteImage(dir, cam0 + "data/1403715273262142976.png", 0);
  WriteImage(dir, cam0 + "data/1403715273312143104.png", 1);
  dir.Write(cam0 + "data.csv",
            "#timestamp [ns],filename\r\n"
            "1403715273262142976,1403715273262142976.png\r\n"
            "1403715273312143104,1403715273312143104.png\r\n");
  dir.Write(cam0 + "sensor.yaml",
            "camera_model: pinhole\nintrinsics: [458.654, 457.296, 367.215, "
            "248.375]\nresolution: [752, 480]\nrate_hz: 20\n");
  struct Case {
    std::string open;
    std::string prefix;
  };
  for (const Case& c :
       {Case{"", cam0}, Case{"mav0", "cam0/"}, Case{"mav0/cam0", ""}}) {
    SCOPED_TRACE(c.open);
    const Dataset d = OpenDataset(dir.Path(c.open));
    EXPECT_EQ(d.format, "euroc");
    ASSERT_EQ(d.frames.size(), 2u);
    EXPECT_NEAR(d.frames[0].timestamp, 1403715273.262142976, 2e-7);
    EXPECT_NEAR(d.frames[1].timestamp - d.frames[0].timestamp, 0.050000128,
                1e-6);
    EXPECT_EQ(d.frames[1].image_path,
              c.prefix + "data/1403715273312143104.png");
    EXPECT_TRUE(std::filesystem::exists(d.ImagePath(1)));
    ASSERT_TRUE(d.camera.has_value());
    EXPECT_EQ(d.camera->format, "euroc");
    EXPECT_EQ(d.camera->camera.width, 752);
    EXPECT_EQ(d.camera_path, d.root + "/" + c.prefix + "sensor.yaml");
  }
  const std::string csv = dir.Path(cam0 + "data.csv");
  auto error_of = [&](const std::string& text) {
    dir.Write(cam0 + "data.csv", text);
    return InputErrorOf([&] { OpenDataset(dir.path()); });
  };
  EXPECT_EQ(error_of("1403715273312143104,1403715273312143104.png\n"
                     "1403715273262142976,1403715273262142976.png\n"),
            csv +
                ":2: timestamp 1403715273262142976 is not after the previous "
                "frame's (1403715273312143104)");
  EXPECT_EQ(error_of("1.5e9,1403715273262142976.png\n"),
            csv +
                ":1: timestamp: expected nanoseconds (a non-negative "
                "integer), got '1.5e9'");
  EXPECT_EQ(error_of("1403715273262142976 1403715273262142976.png\n"),
            csv +
                ":1: expected 'timestamp_ns,filename', got "
                "'1403715273262142976 1403715273262142976.png'");
  EXPECT_THAT(error_of("1,1.png\n"),
              StartsWith(csv + ":1: image 'mav0/cam0/data/1.png' does not "
                               "exist: "));
}

TEST(OpenDataset, KittiTakesTheImageSizeFromTheFirstImage) {
  TempDir dir;
  for (int i = 0; i < 3; ++i) {
    char name[64];
    std::snprintf(name, sizeof(name), "image_0/%06d.png", i);
    WriteImage(dir, name, i, 31, 17);
  }
  dir.Write("times.txt", "0.000000e+00\n1.036026e-01\n2.073381e-01\n");
  dir.Write(
      "calib.txt",
      "P0: 7.188560000000e+02 0 6.071928000000e+02 0 0 7.188560000000e+02 "
      "1.852157000000e+02 0 0 0 1 0\n");
  const Dataset d = OpenDataset(dir.path());
  EXPECT_EQ(d.format, "kitti");
  ASSERT_EQ(d.frames.size(), 3u);
  EXPECT_EQ(d.frames[2].timestamp, 0.2073381);
  EXPECT_EQ(d.frames[2].image_path, "image_0/000002.png");
  ASSERT_TRUE(d.camera.has_value());
  EXPECT_EQ(d.camera->format, "kitti");
  EXPECT_EQ(d.camera->camera.width, 31);
  EXPECT_EQ(d.camera->camera.height, 17);
  EXPECT_EQ(d.camera->camera.fx, 718.856);
  EXPECT_TRUE(d.groundtruth_path.empty());

  dir.Write("times.txt", "0\n0.1\n0.2\n0.3\n");
  EXPECT_EQ(InputErrorOf([&] { OpenDataset(dir.path()); }),
            dir.Path("times.txt") +
                ":4: image 'image_0/000003.png' does not "
                "exist: " +
                dir.Path("image_0/000003.png"));
  dir.Write("times.txt", "0\n0.2\n0.1\n");
  EXPECT_EQ(InputErrorOf([&] { OpenDataset(dir.path()); }),
            dir.Path("times.txt") +
                ":3: timestamp 0.1 is not after the previous frame's (0.2)");
  // The first image cannot give the size.
  dir.Write("times.txt", "0\n");
  dir.Write("image_0/000000.png", "");
  EXPECT_EQ(InputErrorOf([&] { OpenDataset(dir.path()); }),
            dir.Path("image_0/000000.png") +
                ": empty file (0 bytes) (needed for the image size, which " +
                dir.Path("calib.txt") + " does not give)");
}

TEST(OpenDataset, PlainFolder) {
  TempDir dir;
  for (const char* name :
       {"img_10.png", "img_2.png", "img_1.PNG", "img_9.jpg"}) {
    WriteImage(dir, name, 0);
  }
  dir.Write("notes.txt", "not an image");
  // Nothing gives the frame rate: 30 fps, and the dataset says so.
  const Dataset assumed = OpenDataset(dir.path());
  EXPECT_TRUE(assumed.frame_rate_assumed);
  EXPECT_DOUBLE_EQ(assumed.frames[3].timestamp, 3.0 / kAssumedFrameRate);
  DatasetOptions options;
  options.fps = 4;
  const Dataset d = OpenDataset(dir.path(), options);
  EXPECT_EQ(d.format, "folder");
  ASSERT_EQ(d.frames.size(), 4u);
  EXPECT_EQ(d.frames[0].image_path, "img_1.PNG");
  EXPECT_EQ(d.frames[1].image_path, "img_2.png");
  EXPECT_EQ(d.frames[2].image_path, "img_9.jpg");
  EXPECT_EQ(d.frames[3].image_path, "img_10.png");
  EXPECT_EQ(d.frames[3].timestamp, 0.75);
  EXPECT_FALSE(d.frame_rate_assumed);
  EXPECT_FALSE(d.camera.has_value());

  dir.Write("camera.yaml", kCameraYaml);
  const Dataset with_camera = OpenDataset(dir.path());
  ASSERT_TRUE(with_camera.camera.has_value());
  EXPECT_EQ(with_camera.frames[1].timestamp, 1.0 / 25);
  // Options win over the camera file.
  EXPECT_EQ(OpenDataset(dir.path(), options).frames[1].timestamp, 0.25);

  options.fps = 0;
  EXPECT_FALSE(options.Check());
  EXPECT_THROW(OpenDataset(dir.path(), options), CheckError);
}

TEST(OpenDataset, FolderErrors) {
  TempDir dir;
  EXPECT_EQ(InputErrorOf([&] { OpenDataset(dir.Path("none")); }),
            dir.Path("none") + ": no such folder or video file");
  const std::string file = dir.Write("file.txt", "x");
  EXPECT_EQ(InputErrorOf([&] { OpenDataset(file); }),
            file + ": not a folder, nor a video file (.mp4 .m4v .mov .avi .mkv .webm)");
  EXPECT_EQ(InputErrorOf([&] { OpenDataset(dir.path()); }),
            dir.path() +
                ": no recognised dataset layout (expected rgb.txt, "
                "mav0/cam0/data.csv, times.txt with image_0/, or "
                "image files)");
  // Only a folder with an image's name.
  std::filesystem::create_directory(dir.Path("x.png"));
  DatasetOptions options;
  options.fps = 10;
  EXPECT_EQ(InputErrorOf([&] { OpenDataset(dir.path(), options); }),
            dir.path() + ": no image files (empty sequence)");
}

TEST(NaturalLess, OrdersDigitRunsByValue) {
  std::vector<std::string> names = {"b",       "a10",   "a2", "a02",
                                    "a1b",     "a1",    "a",  "frame_100",
                                    "frame_9", "z0001", "10", "9"};
  std::sort(names.begin(), names.end(), NaturalLess);
  EXPECT_EQ(names, (std::vector<std::string>{"9", "10", "a", "a1", "a1b", "a02",
                                             "a2", "a10", "b", "frame_9",
                                             "frame_100", "z0001"}));
  EXPECT_FALSE(NaturalLess("a1", "a1"));
  EXPECT_TRUE(NaturalLess("a01", "a1") != NaturalLess("a1", "a01"));
}

}  // namespace
}  // namespace slamdb
