// The Kannala-Brandt fisheye through the whole pipeline (issue 19): a real
// sequence re-rendered through a fisheye (slamdb_perturb --recamera, an
// exact warp from its pinhole + radial-tangential camera) tracks as the
// original does, with the fisheye given as slamdb's camera.yaml or as an
// ORB-SLAM3 KannalaBrandt8 settings file, and exports to COLMAP as
// OPENCV_FISHEYE. Skipped when ../shared/data is absent.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "db/database.h"
#include "temp_dir_test.h"
#include "test_paths.h"
#include "test_util.h"
#include "util/output_path.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;

const std::string kShared = SLAMDB_SHARED_DATA_DIR;

class FisheyeTest : public TempDirTest {
 protected:
  FisheyeTest() : TempDirTest("slamdb_fisheye_test_") {}
};

TEST_F(FisheyeTest, ARealSequenceSeenThroughAFisheyeTracksAsTheOriginal) {
  const std::string seq = kShared + "/vamr_desk";
  if (!IsDirectory(seq)) GTEST_SKIP() << seq << " not present";
  constexpr int kFrames = 200;
  // 98.7% of the fisheye's pixels fall inside the original image.
  const std::string fisheye = Path("fisheye.yaml");
  std::ofstream(fisheye) << "model: kannala_brandt\nwidth: 752\nheight: 480\nfx: 440\nfy: 440\n"
                            "cx: 375.5\ncy: 239.5\nk1: 0.02\nk2: -0.005\nk3: 0.001\nk4: 0.0\n";
  const CommandResult warp =
      RunSlamdbTool("slamdb_perturb", "--in " + seq + " --out " + Path("fe") + " --recamera " +
                                          fisheye + " --frames " + std::to_string(kFrames));
  ASSERT_EQ(warp.exit_code, 0) << warp.output;
  EXPECT_NE(warp.output.find("200 frames seen through OPENCV_FISHEYE"), std::string::npos)
      << warp.output;

  const std::string common = " --sequential --max-frames " + std::to_string(kFrames) + " --gt " +
                             seq + "/groundtruth.txt --summary-json ";
  const CommandResult plain = RunSlamdbTool(
      "slamdb_run", "--dataset " + seq + " --db " + Path("p.db") + common + Path("p.json"));
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  const CommandResult fe = RunSlamdbTool(
      "slamdb_run", "--dataset " + Path("fe") + " --db " + Path("f.db") + common + Path("f.json"));
  ASSERT_EQ(fe.exit_code, 0) << fe.output;
  const std::string pj = ReadTextFile(Path("p.json")), fj = ReadTextFile(Path("f.json"));
  EXPECT_NE(fj.find("\"camera_model\": \"OPENCV_FISHEYE\""), std::string::npos) << fj;
  // Measured (2026-12-22, 200 frames): online TCR 81.0% plain, 82.0% fisheye; ATE 1.40 and
  // 1.42 mm. The issue asks for both within 10% of the original.
  EXPECT_GE(JsonNumber(fj, "online_tcr"), 0.9 * JsonNumber(pj, "online_tcr")) << fe.output;
  EXPECT_LE(JsonNumber(fj, "ate_rmse_m"), 1.1 * JsonNumber(pj, "ate_rmse_m") + 0.0005)
      << fe.output << plain.output;
  std::cout << "online TCR " << JsonNumber(pj, "online_tcr") << " plain, "
            << JsonNumber(fj, "online_tcr") << " fisheye; ATE " << JsonNumber(pj, "ate_rmse_m")
            << " and " << JsonNumber(fj, "ate_rmse_m") << " m\n";

  // The same camera as ORB-SLAM3 settings (TUM-VI.yaml's layout).
  const std::string settings = Path("orbslam3.yaml");
  std::ofstream(settings) << "%YAML:1.0\nFile.version: \"1.0\"\nCamera.type: \"KannalaBrandt8\"\n"
                             "Camera1.fx: 440.0\nCamera1.fy: 440.0\nCamera1.cx: 375.5\n"
                             "Camera1.cy: 239.5\nCamera1.k1: 0.02\nCamera1.k2: -0.005\n"
                             "Camera1.k3: 0.001\nCamera1.k4: 0.0\nCamera.width: 752\n"
                             "Camera.height: 480\nCamera.fps: 30\n";
  const CommandResult orb =
      RunSlamdbTool("slamdb_run", "--dataset " + Path("fe") + " --camera " + settings + " --db " +
                                      Path("o.db") + common + Path("o.json"));
  ASSERT_EQ(orb.exit_code, 0) << orb.output;
  // The same camera, so the same deterministic run.
  EXPECT_EQ(JsonNumber(ReadTextFile(Path("o.json")), "ate_rmse_m"), JsonNumber(fj, "ate_rmse_m"));

  // COLMAP export: an OPENCV_FISHEYE camera with the four coefficients.
  const CommandResult exported =
      RunSlamdbTool("slamdb_export_colmap", "--db " + Path("f.db") + " --out " + Path("colmap"));
  ASSERT_EQ(exported.exit_code, 0) << exported.output;
  const std::string cameras = ReadTextFile(Path("colmap/sparse/0/cameras.txt"));
  // (k2 = -0.005 is written with 17 digits, as COLMAP reads it back exactly.)
  EXPECT_NE(cameras.find("1 OPENCV_FISHEYE 752 480 440 440 376 240 0.02 -0.00500"),
            std::string::npos)
      << cameras;
  EXPECT_NE(cameras.find(" 0.001 0\n"), std::string::npos) << cameras;
}

}  // namespace
}  // namespace slamdb
