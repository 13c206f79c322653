// Integration tests of the input layer on the real sequences in
// SLAMDB_SHARED_DATA_DIR (skipped when the folder is absent), and on EuRoC,
// KITTI and plain-folder layouts built from their images in a temp folder.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "io/camera_file.h"
#include "io/dataset.h"
#include "io/image.h"
#include "io/io_test_util.h"
#include "io/trajectory.h"
#include "util/output_path.h"
#include "test_paths.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;
using testing_util::TempDir;

std::string Fixture(const std::string& name) {
  return std::string(SLAMDB_SOURCE_DIR) + "/tests/fixtures/" + name;
}

std::string SequenceDir(const std::string& name) {
  return std::string(SLAMDB_SHARED_DATA_DIR) + "/" + name;
}

// The "key: value" numbers of a camera.yaml, read without the YAML reader
// (an independent check of it).
std::map<std::string, double> ReadKeyValues(const std::string& path) {
  std::ifstream in(path);
  std::map<std::string, double> values;
  std::string line;
  while (std::getline(in, line)) {
    line = line.substr(0, line.find('#'));
    const size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::istringstream key(line.substr(0, colon));
    std::string k;
    key >> k;
    values[k] = std::strtod(line.c_str() + colon + 1, nullptr);
  }
  return values;
}

void ExpectCameraEquals(const Camera& c,
                        const std::map<std::string, double>& expected,
                        bool with_size, bool with_distortion) {
  EXPECT_EQ(c.fx, expected.at("fx"));
  EXPECT_EQ(c.fy, expected.at("fy"));
  EXPECT_EQ(c.cx, expected.at("cx"));
  EXPECT_EQ(c.cy, expected.at("cy"));
  if (with_distortion) {
    EXPECT_EQ(c.k1, expected.at("k1"));
    EXPECT_EQ(c.k2, expected.at("k2"));
    EXPECT_EQ(c.p1, expected.at("p1"));
    EXPECT_EQ(c.p2, expected.at("p2"));
    EXPECT_EQ(c.k3, expected.at("k3"));
  }
  if (with_size) {
    EXPECT_EQ(c.width, expected.at("width"));
    EXPECT_EQ(c.height, expected.at("height"));
  }
}

struct Sequence {
  const char* name;
  size_t frames;
  size_t groundtruth_rows;  // As the sequence's README.txt states.
};

void PrintTo(const Sequence& s, std::ostream* os) { *os << s.name; }

class RealSequence : public ::testing::TestWithParam<Sequence> {
 protected:
  void SetUp() override {
    dir_ = SequenceDir(GetParam().name);
    if (!IsDirectory(dir_)) GTEST_SKIP() << dir_ << " not present";
  }
  std::string dir_;
};

TEST_P(RealSequence, OpensWithCameraImagesAndGroundTruth) {
  const Sequence& s = GetParam();
  const Dataset d = OpenDataset(dir_);
  EXPECT_EQ(d.format, "rgb_txt");
  ASSERT_EQ(d.frames.size(), s.frames);
  for (size_t i = 1; i < d.frames.size(); ++i) {
    ASSERT_GT(d.frames[i].timestamp, d.frames[i - 1].timestamp) << i;
  }

  ASSERT_TRUE(d.camera.has_value());
  EXPECT_EQ(d.camera->format, "slamdb");
  const auto expected = ReadKeyValues(dir_ + "/camera.yaml");
  ExpectCameraEquals(d.camera->camera, expected, true, true);
  ASSERT_TRUE(d.camera->fps.has_value());
  EXPECT_EQ(*d.camera->fps, expected.at("fps"));

  for (size_t i = 0; i < d.frames.size(); ++i) {
    cv::Mat image;
    std::string error;
    ASSERT_TRUE(ReadGreyImage(d.ImagePath(i), &image, &error))
        << d.ImagePath(i) << ": " << error;
    ASSERT_EQ(image.type(), CV_8UC1);
    ASSERT_EQ(image.cols, d.camera->camera.width) << d.ImagePath(i);
    ASSERT_EQ(image.rows, d.camera->camera.height) << d.ImagePath(i);
  }

  ASSERT_FALSE(d.groundtruth_path.empty());
  const std::vector<StampedPose> gt = ReadTumTrajectory(d.groundtruth_path);
  EXPECT_EQ(gt.size(), s.groundtruth_rows);
  // Every ground-truth row belongs to a frame.
  size_t f = 0;
  for (const StampedPose& pose : gt) {
    while (f < d.frames.size() && d.frames[f].timestamp < pose.timestamp - 1e-6)
      ++f;
    ASSERT_LT(f, d.frames.size()) << pose.timestamp;
    EXPECT_NEAR(d.frames[f].timestamp, pose.timestamp, 1e-6);
    EXPECT_NEAR(pose.world_from_cam.rotation.norm(), 1.0, 1e-12);
  }
}

INSTANTIATE_TEST_SUITE_P(SharedData, RealSequence,
                         ::testing::Values(Sequence{"vamr_desk", 736, 736},
                                           Sequence{"kitti00_200", 200, 200},
                                           Sequence{"euroc_v101_static", 95,
                                                    74}),
                         [](const ::testing::TestParamInfo<Sequence>& info) {
                           return std::string(info.param.name);
                         });

// The first `n` frames of a real sequence (skips the test when absent).
Dataset FirstFrames(const std::string& name, size_t n) {
  Dataset d = OpenDataset(SequenceDir(name));
  d.frames.resize(std::min(n, d.frames.size()));
  return d;
}

void Link(const std::string& target, const std::string& link) {
  fs::create_directories(fs::path(link).parent_path());
  fs::create_symlink(target, link);
}

TEST(BuiltLayouts, EuRoC) {
  const std::string real = SequenceDir("euroc_v101_static");
  if (!IsDirectory(real)) GTEST_SKIP() << real << " not present";
  const Dataset source = FirstFrames("euroc_v101_static", 5);
  TempDir dir;
  std::string csv = "#timestamp [ns],filename\n";
  for (size_t i = 0; i < source.frames.size(); ++i) {
    const std::string name =
        fs::path(source.frames[i].image_path).filename().string();
    Link(source.ImagePath(i), dir.Path("mav0/cam0/data/" + name));
    csv += name.substr(0, name.find('.')) + "," + name + "\n";
  }
  dir.Write("mav0/cam0/data.csv", csv);
  fs::copy_file(Fixture("euroc_sensor.yaml"),
                dir.Path("mav0/cam0/sensor.yaml"));

  for (const std::string& open :
       {dir.path(), dir.Path("mav0"), dir.Path("mav0/cam0")}) {
    SCOPED_TRACE(open);
    const Dataset d = OpenDataset(open);
    EXPECT_EQ(d.format, "euroc");
    ASSERT_EQ(d.frames.size(), source.frames.size());
    for (size_t i = 0; i < d.frames.size(); ++i) {
      // rgb.txt keeps microseconds of the nanosecond stamps.
      EXPECT_NEAR(d.frames[i].timestamp, source.frames[i].timestamp, 1e-6);
      cv::Mat image;
      std::string error;
      ASSERT_TRUE(ReadGreyImage(d.ImagePath(i), &image, &error)) << error;
      EXPECT_EQ(image.cols, 752);
      EXPECT_EQ(image.rows, 480);
    }
    ASSERT_TRUE(d.camera.has_value());
    EXPECT_EQ(d.camera->format, "euroc");
    ExpectCameraEquals(d.camera->camera, ReadKeyValues(real + "/camera.yaml"),
                       true, true);
    EXPECT_EQ(d.camera->fps, 20.0);
  }
}

TEST(BuiltLayouts, Kitti) {
  const std::string real = SequenceDir("kitti00_200");
  if (!IsDirectory(real)) GTEST_SKIP() << real << " not present";
  const Dataset source = FirstFrames("kitti00_200", 5);
  TempDir dir;
  std::string times;
  for (size_t i = 0; i < source.frames.size(); ++i) {
    char name[64], stamp[64];
    std::snprintf(name, sizeof(name), "image_0/%06zu.png", i);
    std::snprintf(stamp, sizeof(stamp), "%e\n", source.frames[i].timestamp);
    Link(source.ImagePath(i), dir.Path(name));
    times += stamp;
  }
  dir.Write("times.txt", times);
  fs::copy_file(Fixture("kitti_calib.txt"), dir.Path("calib.txt"));

  const Dataset d = OpenDataset(dir.path());
  EXPECT_EQ(d.format, "kitti");
  ASSERT_EQ(d.frames.size(), source.frames.size());
  for (size_t i = 0; i < d.frames.size(); ++i) {
    EXPECT_NEAR(d.frames[i].timestamp, source.frames[i].timestamp, 1e-6);
    EXPECT_TRUE(IsRegularFile(d.ImagePath(i)));
  }
  ASSERT_TRUE(d.camera.has_value());
  EXPECT_EQ(d.camera->format, "kitti");
  // The size comes from the first image.
  ExpectCameraEquals(d.camera->camera, ReadKeyValues(real + "/camera.yaml"),
                     true, true);
}

TEST(BuiltLayouts, PlainFolder) {
  const std::string real = SequenceDir("vamr_desk");
  if (!IsDirectory(real)) GTEST_SKIP() << real << " not present";
  const Dataset source = FirstFrames("vamr_desk", 5);
  TempDir dir;
  for (size_t i = 0; i < source.frames.size(); ++i) {
    Link(source.ImagePath(i),
         dir.Path(fs::path(source.frames[i].image_path).filename().string()));
  }
  DatasetOptions options;
  options.fps = 30;
  const Dataset d = OpenDataset(dir.path(), options);
  EXPECT_EQ(d.format, "folder");
  ASSERT_EQ(d.frames.size(), source.frames.size());
  for (size_t i = 0; i < d.frames.size(); ++i) {
    EXPECT_EQ(d.frames[i].image_path,
              fs::path(source.frames[i].image_path).filename().string());
    // rgb.txt has frame_index / 30 with 6 decimals.
    EXPECT_NEAR(d.frames[i].timestamp, source.frames[i].timestamp, 1e-6);
  }
  EXPECT_FALSE(d.camera.has_value());

  // A camera.yaml written by WriteCameraYaml gives camera and fps.
  WriteCameraYaml(dir.Path("camera.yaml"), source.camera->camera,
                  source.camera->fps, "copy of vamr_desk/camera.yaml");
  const Dataset with_camera = OpenDataset(dir.path());
  ASSERT_TRUE(with_camera.camera.has_value());
  ExpectCameraEquals(with_camera.camera->camera,
                     ReadKeyValues(real + "/camera.yaml"), true, true);
  EXPECT_NEAR(with_camera.frames[4].timestamp, source.frames[4].timestamp,
              1e-6);
}

}  // namespace
}  // namespace slamdb
