#include "io/camera_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "io/io_test_util.h"
#include "util/check.h"
#include "util/output_path.h"
#include "test_paths.h"

namespace slamdb {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;
using testing_util::InputErrorOf;
using testing_util::TempDir;

std::string Fixture(const std::string& name) {
  return std::string(SLAMDB_SOURCE_DIR) + "/tests/fixtures/" + name;
}

// The slamdb camera.yaml lines of a valid camera, for editing.
const char kSlamdbYaml[] =
    "# test camera\n"
    "width: 752\n"
    "height: 480\n"
    "fx: 458.654\n"
    "fy: 457.296\n"
    "cx: 367.215\n"
    "cy: 248.375\n"
    "k1: -0.28340811\n"
    "k2: 0.07395907\n"
    "p1: 0.00019359\n"
    "p2: 1.76187114e-05\n"
    "k3: 0.0\n"
    "fps: 20.0\n";

// kSlamdbYaml with the line starting with `key` replaced by `line` (removed
// when `line` is empty).
std::string Edited(const std::string& key, const std::string& line) {
  std::string text = kSlamdbYaml;
  const size_t begin = text.find("\n" + key + ":") + 1;
  const size_t end = text.find('\n', begin) + 1;
  text.replace(begin, end - begin, line.empty() ? "" : line + "\n");
  return text;
}

void ExpectEuRoCCam0(const Camera& c) {
  EXPECT_EQ(c.width, 752);
  EXPECT_EQ(c.height, 480);
  EXPECT_EQ(c.fx, 458.654);
  EXPECT_EQ(c.fy, 457.296);
  EXPECT_EQ(c.cx, 367.215);
  EXPECT_EQ(c.cy, 248.375);
  EXPECT_EQ(c.k1, -0.28340811);
  EXPECT_EQ(c.k2, 0.07395907);
  EXPECT_EQ(c.p1, 0.00019359);
  EXPECT_EQ(c.p2, 1.76187114e-05);
  EXPECT_EQ(c.k3, 0.0);
}

TEST(CameraFile, LoadsOrbSlam3OldFormatTum1) {
  const CameraFile f = LoadCameraFile(Fixture("TUM1.yaml"));
  EXPECT_EQ(f.format, "orbslam3");
  const Camera& c = f.camera;
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  EXPECT_EQ(c.fx, 517.306408);
  EXPECT_EQ(c.fy, 516.469215);
  EXPECT_EQ(c.cx, 318.643040);
  EXPECT_EQ(c.cy, 255.313989);
  EXPECT_EQ(c.k1, 0.262383);
  EXPECT_EQ(c.k2, -0.953104);
  EXPECT_EQ(c.p1, -0.005358);
  EXPECT_EQ(c.p2, 0.002628);
  EXPECT_EQ(c.k3, 1.163314);
  ASSERT_TRUE(f.fps.has_value());
  EXPECT_EQ(*f.fps, 30.0);
}

TEST(CameraFile, LoadsOrbSlam3V1EuRoC) {
  const CameraFile f = LoadCameraFile(Fixture("EuRoC.yaml"));
  EXPECT_EQ(f.format, "orbslam3");
  ExpectEuRoCCam0(f.camera);
  EXPECT_EQ(f.fps, 20.0);
}

TEST(CameraFile, LoadsEuRoCSensorYaml) {
  const CameraFile f = LoadCameraFile(Fixture("euroc_sensor.yaml"));
  EXPECT_EQ(f.format, "euroc");
  ExpectEuRoCCam0(f.camera);
  EXPECT_EQ(f.fps, 20.0);
}

TEST(CameraFile, LoadsKittiCalibWithoutSize) {
  const CameraFile f = LoadCameraFile(Fixture("kitti_calib.txt"));
  EXPECT_EQ(f.format, "kitti");
  EXPECT_EQ(f.camera.fx, 718.856);
  EXPECT_EQ(f.camera.fy, 718.856);
  EXPECT_EQ(f.camera.cx, 607.1928);
  EXPECT_EQ(f.camera.cy, 185.2157);
  EXPECT_FALSE(f.camera.HasDistortion());
  EXPECT_EQ(f.camera.width, 0);
  EXPECT_EQ(f.camera.height, 0);
  EXPECT_FALSE(f.fps.has_value());
}

TEST(CameraFile, LoadsSlamdbYaml) {
  TempDir dir;
  const CameraFile f = LoadCameraFile(dir.Write("camera.yaml", kSlamdbYaml));
  EXPECT_EQ(f.format, "slamdb");
  ExpectEuRoCCam0(f.camera);
  EXPECT_EQ(f.fps, 20.0);
  // Distortion and fps are optional.
  std::string pinhole = kSlamdbYaml;
  pinhole = pinhole.substr(0, pinhole.find("k1:"));
  const CameraFile p = LoadCameraFile(dir.Write("pinhole.yaml", pinhole));
  EXPECT_FALSE(p.camera.HasDistortion());
  EXPECT_FALSE(p.fps.has_value());
}

TEST(CameraFile, WriteRoundTripsExactly) {
  TempDir dir;
  Camera c;
  c.width = 1241;
  c.height = 376;
  c.fx = 718.856;
  c.fy = 1.0 / 3.0 * 2000;
  c.cx = 607.1928;
  c.cy = 185.2157;
  c.k1 = -0.1234567890123456789;
  c.k2 = 1e-17;
  c.p1 = 0;
  c.p2 = -2.5e-5;
  c.k3 = 0.5;
  const std::string path = dir.Path("out.yaml");
  WriteCameraYaml(path, c, 10.0, "written by a test\nsecond line");
  const CameraFile f = LoadCameraFile(path);
  EXPECT_EQ(f.format, "slamdb");
  EXPECT_EQ(f.camera.width, c.width);
  EXPECT_EQ(f.camera.height, c.height);
  EXPECT_EQ(f.camera.fx, c.fx);
  EXPECT_EQ(f.camera.fy, c.fy);
  EXPECT_EQ(f.camera.cx, c.cx);
  EXPECT_EQ(f.camera.cy, c.cy);
  EXPECT_EQ(f.camera.k1, c.k1);
  EXPECT_EQ(f.camera.k2, c.k2);
  EXPECT_EQ(f.camera.p1, c.p1);
  EXPECT_EQ(f.camera.p2, c.p2);
  EXPECT_EQ(f.camera.k3, c.k3);
  EXPECT_EQ(f.fps, 10.0);
  const std::string text = ReadFileToString(path);
  EXPECT_THAT(text, StartsWith("# written by a test\n# second line\n"));

  WriteCameraYaml(path, c, std::nullopt, "");
  EXPECT_FALSE(LoadCameraFile(path).fps.has_value());
  // Only the final file is left behind.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);

  Camera invalid = c;
  invalid.fx = -1;
  EXPECT_THROW(WriteCameraYaml(path, invalid, std::nullopt, ""), CheckError);
}

TEST(CameraFile, SlamdbErrorsNameTheFile) {
  TempDir dir;
  auto error_of = [&dir](const std::string& text) {
    const std::string path = dir.Write("camera.yaml", text);
    return InputErrorOf([&] { LoadCameraFile(path); });
  };
  const std::string path = dir.Path("camera.yaml");
  EXPECT_EQ(error_of(Edited("fy", "")), path + ": missing key 'fy'");
  EXPECT_EQ(error_of(Edited("fx", "fx: abc")),
            path + ":4: fx: expected a number, got 'abc'");
  EXPECT_EQ(error_of(Edited("fx", "fx: nan")),
            path + ":4: fx: expected a number, got 'nan'");
  EXPECT_EQ(error_of(Edited("cy", "cy: 1e999")),
            path + ":7: cy: expected a number, got '1e999'");
  EXPECT_EQ(error_of(Edited("fx", "fx: -5")),
            path + ": invalid camera: fx must be positive (got -5)");
  EXPECT_EQ(error_of(Edited("fy", "fy: 0")),
            path + ": invalid camera: fy must be positive (got 0)");
  EXPECT_EQ(error_of(Edited("width", "width: -752")),
            path +
                ": invalid camera: image size must be positive (got "
                "-752x480)");
  EXPECT_EQ(error_of(Edited("width", "width: 752.5")),
            path + ":2: width: expected an integer, got '752.5'");
  EXPECT_EQ(error_of(Edited("fps", "fps: 0")),
            path + ": invalid camera: fps must be positive (got 0.0)");
  EXPECT_EQ(error_of(Edited("fy", "  fy: 457.296")),
            path + ":5: illegal map value");  // yaml-cpp's message.
  EXPECT_EQ(error_of(Edited("fy", "fx: 457.296")),
            path + ":5: duplicate key 'fx' (first on line 4)");
  EXPECT_EQ(error_of("width: 752\nheight: 480\n"),
            path +
                ": not a camera file: no 'fx' (slamdb), "
                "'Camera.fx'/'Camera1.fx' (ORB-SLAM3), 'intrinsics' "
                "(EuRoC sensor.yaml) or 'P0:' (KITTI calib.txt)");
  EXPECT_EQ(error_of("- fx\n- fy\n"),
            path +
                ": not a camera file (expected 'key: value' lines, got a "
                "sequence)");
  const std::string missing = dir.Path("nope.yaml");
  EXPECT_EQ(InputErrorOf([&] { LoadCameraFile(missing); }),
            missing + ": no such file");
}

TEST(CameraFile, OrbSlam3Errors) {
  TempDir dir;
  const std::string tum1 = ReadFileToString(Fixture("TUM1.yaml"));
  const std::string euroc = ReadFileToString(Fixture("EuRoC.yaml"));
  auto replaced = [](std::string text, const std::string& from,
                     const std::string& to) {
    const size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return text.replace(at, from.size(), to);
  };
  auto error_of = [&dir](const std::string& text) {
    const std::string path = dir.Write("settings.yaml", text);
    return InputErrorOf([&] { LoadCameraFile(path); });
  };
  const std::string path = dir.Path("settings.yaml");

  EXPECT_EQ(error_of(replaced(tum1, "Camera.k1: 0.262383\n", "")),
            path + ": missing key 'Camera.k1'");
  EXPECT_EQ(error_of(replaced(tum1, "Camera.fx: 517.306408", "Camera.fx: abc")),
            path + ":9: Camera.fx: expected a number, got 'abc'");
  EXPECT_EQ(error_of(replaced(euroc, "Camera1.fy: 457.296", "Camera1.fy: -1")),
            path + ": invalid camera: fy must be positive (got -1)");
  // A fisheye needs its four coefficients.
  EXPECT_EQ(error_of(replaced(euroc, "Camera.type: \"PinHole\"",
                              "Camera.type: \"KannalaBrandt8\"")),
            path + ": missing key 'Camera1.k3'");
  EXPECT_EQ(error_of(replaced(euroc, "Camera.type: \"PinHole\"", "Camera.type: \"Fish\"")),
            path + ":20: Camera.type: unknown camera type 'Fish' (expected \"PinHole\" or "
                   "\"KannalaBrandt8\")");
  EXPECT_EQ(error_of(replaced(euroc, "File.version: \"1.0\"",
                              "File.version: \"2.0\"")),
            path +
                ":18: File.version: unsupported ORB-SLAM3 settings version "
                "'2.0' (expected \"1.0\")");
  // v1.0 files use Camera1.*; old keys alone are not enough.
  EXPECT_EQ(error_of(replaced(euroc, "Camera1.fx", "Camera.fx")),
            path + ": missing key 'Camera1.fx'");
  EXPECT_EQ(error_of(replaced(euroc, "   cols: 4", "    cols: 4")),
            path + ":49: illegal map value");  // yaml-cpp's message.

  // ORB-SLAM2 files without a size give width = height = 0.
  std::string no_size = replaced(tum1, "Camera.width: 640\n", "");
  no_size = replaced(no_size, "Camera.height: 480\n", "");
  const CameraFile f = LoadCameraFile(dir.Write("orbslam2.yaml", no_size));
  EXPECT_EQ(f.camera.width, 0);
  EXPECT_EQ(f.camera.height, 0);
  EXPECT_EQ(f.camera.fx, 517.306408);
  // A width without a height is an error.
  EXPECT_EQ(error_of(replaced(tum1, "Camera.height: 480\n", "")),
            path + ": missing key 'Camera.height'");
}

TEST(CameraFile, EuRoCAndKittiErrors) {
  TempDir dir;
  const std::string sensor = ReadFileToString(Fixture("euroc_sensor.yaml"));
  auto error_of = [&dir](const std::string& name, const std::string& text) {
    const std::string path = dir.Write(name, text);
    return InputErrorOf([&] { LoadCameraFile(path); });
  };
  std::string omni = sensor;
  omni.replace(omni.find("camera_model: pinhole"), 21, "camera_model: omni");
  EXPECT_EQ(error_of("sensor.yaml", omni),
            dir.Path("sensor.yaml") +
                ":17: camera_model: camera model 'omni' is not supported "
                "(expected 'pinhole')");
  std::string three = sensor;
  three.replace(three.find("367.215, 248.375]"), 17, "367.215]");
  EXPECT_EQ(error_of("sensor.yaml", three),
            dir.Path("sensor.yaml") +
                ":18: intrinsics: expected 4 numbers [fu, fv, cu, cv], got 3");

  EXPECT_EQ(
      error_of("calib.txt", "P0: 1 0 2 0 0 1 2 0 0 0 1\n"),
      dir.Path("calib.txt") +
          ":1: P0: expected 12 numbers (a 3x4 projection matrix), got 11");
  EXPECT_EQ(error_of("calib.txt", "P1: 1\nP0: 1 0 2 0 0 1 2 0 0 0 abc 0\n"),
            dir.Path("calib.txt") + ":2: P0: expected a number, got 'abc'");
  EXPECT_THAT(error_of("calib.txt", "P0: 1 0.5 2 0 0 1 2 0 0 0 1 0\n"),
              StartsWith(dir.Path("calib.txt") + ":1: P0: not of the form"));
  EXPECT_EQ(
      error_of("calib.txt", "P0: -7 0 2 0 0 7 2 0 0 0 1 0\n"),
      dir.Path("calib.txt") + ": invalid camera: fx must be positive (got -7)");
}

// ORB-SLAM3's TUM-VI settings (Examples/Monocular/TUM-VI.yaml), a
// KannalaBrandt8 fisheye; and the same camera in slamdb's own file, written
// and read back.
TEST(LoadCameraFile, KannalaBrandtFisheyes) {
  TempDir dir;
  const std::string orbslam3 = dir.Write("TUM-VI.yaml",
                                         "%YAML:1.0\n"
                                         "File.version: \"1.0\"\n"
                                         "Camera.type: \"KannalaBrandt8\"\n"
                                         "Camera1.fx: 190.978477\n"
                                         "Camera1.fy: 190.973307\n"
                                         "Camera1.cx: 254.931706\n"
                                         "Camera1.cy: 256.897442\n"
                                         "Camera1.k1: 0.003482389402\n"
                                         "Camera1.k2: 0.000715034845\n"
                                         "Camera1.k3: -0.002053236141\n"
                                         "Camera1.k4: 0.000202936736\n"
                                         "Camera.width: 512\n"
                                         "Camera.height: 512\n"
                                         "Camera.fps: 20\n");
  const CameraFile f = LoadCameraFile(orbslam3);
  EXPECT_EQ(f.format, "orbslam3");
  EXPECT_TRUE(f.camera.IsFisheye());
  EXPECT_EQ(f.camera.ModelName(), "OPENCV_FISHEYE");
  EXPECT_DOUBLE_EQ(f.camera.k3, -0.002053236141);
  EXPECT_DOUBLE_EQ(f.camera.k4, 0.000202936736);
  EXPECT_EQ(f.camera.p1, 0);

  const std::string own = dir.Path("camera.yaml");
  WriteCameraYaml(own, f.camera, 20.0, "fisheye");
  const CameraFile back = LoadCameraFile(own);
  EXPECT_EQ(back.format, "slamdb");
  EXPECT_TRUE(back.camera.IsFisheye());
  for (double Camera::*field : {&Camera::fx, &Camera::fy, &Camera::cx, &Camera::cy, &Camera::k1,
                                &Camera::k2, &Camera::k3, &Camera::k4}) {
    EXPECT_EQ(back.camera.*field, f.camera.*field);
  }
  // Missing coefficients and the other model's keys are named.
  const std::string text = "model: kannala_brandt\nwidth: 512\nheight: 512\nfx: 190\nfy: 190\n"
                           "cx: 255\ncy: 257\nk1: 0.003\nk2: 0.0007\nk3: -0.002\n";
  const std::string missing = dir.Write("missing.yaml", text);
  EXPECT_EQ(InputErrorOf([&] { LoadCameraFile(missing); }), missing + ": missing key 'k4'");
  const std::string radtan = dir.Write("p1.yaml", text + "k4: 0.0002\np1: 0.001\n");
  EXPECT_EQ(InputErrorOf([&] { LoadCameraFile(radtan); }),
            radtan + ":12: p1: p1 is not a kannala_brandt coefficient");
  const std::string unknown = dir.Write("unknown.yaml", "model: fish\n" + text.substr(22));
  EXPECT_EQ(InputErrorOf([&] { LoadCameraFile(unknown); }),
            unknown + ":1: model: unknown camera model 'fish' (expected pinhole or kannala_brandt)");
}

}  // namespace
}  // namespace slamdb
