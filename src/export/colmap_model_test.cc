#include "export/colmap_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "util/check.h"
#include "util/output_path.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    path_ = (fs::temp_directory_path() / ("slamdb_colmap_model_test_" + std::to_string(::getpid()) +
                                          "_" + std::to_string(counter++)))
                .string();
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

Eigen::Vector4d Qvec(double angle, const Eigen::Vector3d& axis) {
  const Eigen::Quaterniond q(Eigen::AngleAxisd(angle, axis.normalized()));
  return {q.w(), q.x(), q.y(), q.z()};
}

// Two cameras, three images (one without points), two points: every field
// with a value that a lossy format would change.
ColmapModel MakeModel() {
  ColmapModel m;
  m.cameras.push_back({1, kColmapPinhole, 480, 360, {384.1, 384.2, 240.0, 180.5}});
  m.cameras.push_back(
      {2,
       kColmapOpenCv,
       752,
       480,
       {420.506712, 420.61094, 355.708298, 250.836787, -0.296681, 0.080857, 1.0 / 3, -1e-7}});
  ColmapImage a;
  a.image_id = 1;
  a.qvec = Qvec(0.3, {0.1, 1, 0.2});
  a.tvec = {0.1, -2.0 / 3, 1e-13};
  a.camera_id = 1;
  a.name = "images/000000.png";
  a.points2d = {{{10.5, 20.25}, 1}, {{1.0 / 3, 479.5}, kColmapInvalidPoint3dId}, {{5, 6}, 8}};
  ColmapImage b = a;
  b.image_id = 2;
  b.qvec = Qvec(-0.7, {1, 0, 0.5});
  b.camera_id = 2;
  b.name = "images/000001.png";
  b.points2d = {{{100.125, 200.875}, 8}, {{7, 8}, 1}};
  ColmapImage c = a;
  c.image_id = 5;
  c.name = "images/000004.png";
  c.points2d.clear();
  m.images = {a, b, c};
  m.points3d.push_back({1, {1.0 / 3, -2.5, 7.125}, {128, 0, 255}, 0.123456789, {{1, 0}, {2, 1}}});
  m.points3d.push_back({8, {-1e-9, 4, 2.0 / 7}, {1, 2, 3}, 1.0 / 3, {{1, 2}, {2, 0}}});
  return m;
}

// `a` read back from files written from `b` (whose quaternions the writers
// normalize).
void ExpectSameModel(const ColmapModel& a, const ColmapModel& b) {
  ASSERT_EQ(a.cameras.size(), b.cameras.size());
  for (size_t i = 0; i < a.cameras.size(); ++i) {
    EXPECT_EQ(a.cameras[i].camera_id, b.cameras[i].camera_id);
    EXPECT_EQ(a.cameras[i].model_id, b.cameras[i].model_id);
    EXPECT_EQ(a.cameras[i].width, b.cameras[i].width);
    EXPECT_EQ(a.cameras[i].height, b.cameras[i].height);
    EXPECT_EQ(a.cameras[i].params, b.cameras[i].params);
  }
  ASSERT_EQ(a.images.size(), b.images.size());
  for (size_t i = 0; i < a.images.size(); ++i) {
    const ColmapImage& x = a.images[i];
    const ColmapImage& y = b.images[i];
    EXPECT_EQ(x.image_id, y.image_id);
    EXPECT_EQ(x.qvec, Eigen::Vector4d(y.qvec / y.qvec.norm())) << x.image_id;
    EXPECT_EQ(x.tvec, y.tvec) << x.image_id;
    EXPECT_EQ(x.camera_id, y.camera_id);
    EXPECT_EQ(x.name, y.name);
    ASSERT_EQ(x.points2d.size(), y.points2d.size());
    for (size_t j = 0; j < x.points2d.size(); ++j) {
      EXPECT_EQ(x.points2d[j].xy, y.points2d[j].xy);
      EXPECT_EQ(x.points2d[j].point3d_id, y.points2d[j].point3d_id);
    }
  }
  ASSERT_EQ(a.points3d.size(), b.points3d.size());
  for (size_t i = 0; i < a.points3d.size(); ++i) {
    const ColmapPoint3D& x = a.points3d[i];
    const ColmapPoint3D& y = b.points3d[i];
    EXPECT_EQ(x.point3d_id, y.point3d_id);
    EXPECT_EQ(x.xyz, y.xyz);
    EXPECT_EQ(x.rgb, y.rgb);
    EXPECT_EQ(x.error, y.error);
    ASSERT_EQ(x.track.size(), y.track.size());
    for (size_t j = 0; j < x.track.size(); ++j) {
      EXPECT_EQ(x.track[j].image_id, y.track[j].image_id);
      EXPECT_EQ(x.track[j].point2d_idx, y.track[j].point2d_idx);
    }
  }
}

std::vector<std::string> Lines(const std::string& path) {
  std::istringstream in(ReadFileToString(path));
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

TEST(ColmapModelTest, CameraModelTableIsColmaps) {
  EXPECT_STREQ(FindColmapCameraModel(kColmapPinhole)->name, "PINHOLE");
  EXPECT_EQ(FindColmapCameraModel(kColmapOpenCv)->num_params, 8);
  EXPECT_EQ(FindColmapCameraModel("FULL_OPENCV")->id, kColmapFullOpenCv);
  EXPECT_EQ(FindColmapCameraModel("FULL_OPENCV")->num_params, 12);
  EXPECT_EQ(FindColmapCameraModel("SIMPLE_RADIAL")->id, kColmapSimpleRadial);
  EXPECT_EQ(FindColmapCameraModel(11), nullptr);
  EXPECT_EQ(FindColmapCameraModel("pinhole"), nullptr);
}

TEST(ColmapModelTest, TextAndBinaryReadBackExactly) {
  const ColmapModel model = MakeModel();
  ASSERT_EQ(model.Validate(), "");
  TempDir dir;
  WriteColmapModelText(model, dir.path());
  WriteColmapModelBinary(model, dir.path());
  ExpectSameModel(ReadColmapModelText(dir.path()), model);
  ExpectSameModel(ReadColmapModelBinary(dir.path()), model);
  ExpectSameModel(ReadColmapModel(dir.path()), model);
}

TEST(ColmapModelTest, TextIsColmapsFormat) {
  TempDir dir;
  WriteColmapModelText(MakeModel(), dir.path());
  const std::vector<std::string> cameras = Lines(dir.path() + "/cameras.txt");
  ASSERT_EQ(cameras.size(), 5u);
  EXPECT_EQ(cameras[0], "# Camera list with one line of data per camera:");
  EXPECT_EQ(cameras[1], "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]");
  EXPECT_EQ(cameras[2], "# Number of cameras: 2");
  EXPECT_EQ(cameras[3], "1 PINHOLE 480 360 384.10000000000002 384.19999999999999 240 180.5");
  EXPECT_EQ(cameras[4],
            "2 OPENCV 752 480 420.50671199999999 420.61094000000003 355.70829800000001 "
            "250.83678699999999 -0.29668099999999997 0.080856999999999998 "
            "0.33333333333333331 -9.9999999999999995e-08");
  const std::vector<std::string> images = Lines(dir.path() + "/images.txt");
  ASSERT_EQ(images.size(), 10u);
  EXPECT_EQ(images[0], "# Image list with two lines of data per image:");
  EXPECT_EQ(images[1], "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME");
  EXPECT_EQ(images[2], "#   POINTS2D[] as (X, Y, POINT3D_ID)");
  // 4 observations over 3 images.
  EXPECT_EQ(images[3], "# Number of images: 3, mean observations per image: 1.3333333333333333");
  EXPECT_THAT(images[4], ::testing::StartsWith("1 0.98"));
  EXPECT_THAT(images[4], ::testing::EndsWith(" 0.10000000000000001 -0.66666666666666663 "
                                             "1e-13 1 images/000000.png"));
  EXPECT_EQ(images[5], "10.5 20.25 1 0.33333333333333331 479.5 -1 5 6 8");
  EXPECT_EQ(images[9], "");  // An image without points has an empty POINTS2D line.
  const std::vector<std::string> points = Lines(dir.path() + "/points3D.txt");
  ASSERT_EQ(points.size(), 5u);
  EXPECT_EQ(points[0], "# 3D point list with one line of data per point:");
  EXPECT_EQ(points[1],
            "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)");
  EXPECT_EQ(points[2], "# Number of points: 2, mean track length: 2");
  EXPECT_EQ(points[3], "1 0.33333333333333331 -2.5 7.125 128 0 255 0.123456789 1 0 2 1");
}

TEST(ColmapModelTest, BinaryIsColmapsLayout) {
  TempDir dir;
  const ColmapModel model = MakeModel();
  WriteColmapModelBinary(model, dir.path());
  const std::string cameras = ReadFileToString(dir.path() + "/cameras.bin");
  // uint64 count, then per camera uint32 id, int32 model, uint64 w, h, doubles.
  EXPECT_EQ(cameras.size(), 8u + (24 + 4 * 8) + (24 + 8 * 8));
  EXPECT_EQ(cameras.substr(0, 8), std::string("\x02\0\0\0\0\0\0\0", 8));
  EXPECT_EQ(cameras.substr(8, 8), std::string("\x01\0\0\0\x01\0\0\0", 8));
  const std::string images = ReadFileToString(dir.path() + "/images.bin");
  size_t expected = 8;
  for (const ColmapImage& image : model.images) {
    expected += 4 + 7 * 8 + 4 + image.name.size() + 1 + 8 + 24 * image.points2d.size();
  }
  EXPECT_EQ(images.size(), expected);
  // A point2D without a 3-D point: id 2^64 - 1.
  const size_t second_point = 8 + 4 + 56 + 4 + model.images[0].name.size() + 1 + 8 + 24;
  EXPECT_EQ(images.substr(second_point + 16, 8), std::string(8, '\xff'));
  const std::string points = ReadFileToString(dir.path() + "/points3D.bin");
  EXPECT_EQ(points.size(), 8u + 2 * (8 + 24 + 3 + 8 + 8 + 2 * 8));
}

TEST(ColmapModelTest, ValidateFindsBrokenLinks) {
  ColmapModel m = MakeModel();
  m.images[0].points2d[1].point3d_id = 8;  // Not in point 8's track.
  EXPECT_THAT(m.Validate(), HasSubstr("image 1: point2D 1 links to point 8"));
  TempDir dir;
  EXPECT_THROW(WriteColmapModelText(m, dir.path()), CheckError);

  m = MakeModel();
  m.points3d[0].track.push_back({5, 0});  // Image 5 has no point2D 0.
  EXPECT_THAT(m.Validate(), HasSubstr("point 1: track element (5, 0) does not link back"));
  m = MakeModel();
  m.cameras[1].params.pop_back();
  EXPECT_THAT(m.Validate(), HasSubstr("camera 2: OPENCV needs 8 parameters, not 7"));
  m = MakeModel();
  m.images[1].name = "my image.png";
  EXPECT_THAT(m.Validate(), HasSubstr("has whitespace"));
  m = MakeModel();
  m.images[2].camera_id = 3;
  EXPECT_THAT(m.Validate(), HasSubstr("image 5: unknown camera 3"));
}

TEST(ColmapModelTest, MalformedFilesNameTheFileAndPlace) {
  TempDir dir;
  WriteColmapModelText(MakeModel(), dir.path());
  WriteColmapModelBinary(MakeModel(), dir.path());
  std::ofstream(dir.path() + "/cameras.txt") << "# header\n1 PINHOLE 480 360 384 384 240\n";
  try {
    ReadColmapModelText(dir.path());
    ADD_FAILURE() << "a short camera line was read";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cameras.txt:2: PINHOLE needs 4 parameters"));
  }
  std::ofstream(dir.path() + "/cameras.txt") << "1 PINHOLE 480 360 384 x 240 180\n";
  EXPECT_THROW(ReadColmapModelText(dir.path()), InputError);
  const std::string images = ReadFileToString(dir.path() + "/images.bin");
  WriteFileAtomically(dir.path() + "/images.bin", images.substr(0, images.size() - 3));
  try {
    ReadColmapModelBinary(dir.path());
    ADD_FAILURE() << "a truncated images.bin was read";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("images.bin: byte"));
    EXPECT_THAT(e.what(), HasSubstr("file ends early"));
  }
  WriteFileAtomically(dir.path() + "/points3D.bin", std::string("\xff\xff\xff\xff\0\0\0\0", 8));
  EXPECT_THROW(ReadColmapModelBinary(dir.path()), InputError);
}

TEST(ColmapModelTest, ReadModelPrefersBinaryLikeColmap) {
  TempDir dir;
  ColmapModel text_model = MakeModel();
  text_model.points3d[0].error = 9;
  WriteColmapModelText(text_model, dir.path());
  EXPECT_EQ(ReadColmapModel(dir.path()).points3d[0].error, 9);
  WriteColmapModelBinary(MakeModel(), dir.path());
  EXPECT_EQ(ReadColmapModel(dir.path()).points3d[0].error, 0.123456789);
}

}  // namespace
}  // namespace slamdb
