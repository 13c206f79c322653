// slamdb_calibrate end to end: data/synth_room (rendered by slamdb_synth
// with an exactly known camera) is run with a camera 4% and 5 px off; the
// tool refines it from that run's map, and a second run with the refined
// camera is more accurate; slamdb_run --self-calibrate on the sample and on
// kitti00_200 (calibrated on its first half, checked on its second). Plus
// the tools' user errors.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "db/database.h"
#include "db/db_test_util.h"
#include "io/camera_file.h"
#include "temp_dir_test.h"
#include "test_util.h"
#include "test_paths.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const std::string kSample = std::string(SLAMDB_SOURCE_DIR) + "/data/synth_room";
const std::string kShared = SLAMDB_SHARED_DATA_DIR;

CommandResult RunTool(const std::string& name, const std::string& args) {
  return RunCommand(std::string(SLAMDB_TOOLS_DIR) + "/" + name + " " + args + " 2>&1");
}

class CalibrateToolTest : public TempDirTest {
 protected:
  CalibrateToolTest() : TempDirTest("slamdb_calibrate_test_") {}

  std::vector<std::string> Entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename());
    std::sort(names.begin(), names.end());
    return names;
  }

  // Runs slamdb_run on `sequence` with `camera`; returns the summary JSON.
  std::string RunSequence(const std::string& sequence, const std::string& camera,
                          const std::string& db) {
    const std::string json = Path(db + ".json");
    const CommandResult r =
        RunTool("slamdb_run", "--dataset " + sequence + " --camera " + camera + " --db " +
                                  Path(db) + " --gt " + sequence + "/groundtruth.txt" +
                                  " --summary-json " + json + " --sequential");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    std::ifstream in(json);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  std::string RunSample(const std::string& camera, const std::string& db) {
    return RunSequence(kSample, camera, db);
  }
};

TEST_F(CalibrateToolTest, WrongCameraIsRefinedToTheRenderedOne) {
  const Camera truth = LoadCameraFile(kSample + "/camera.yaml").camera;
  Camera wrong = truth;
  wrong.fx = wrong.fy = 400;  // 384 rendered.
  wrong.cx += 5;
  wrong.cy -= 4;
  WriteCameraYaml(Path("wrong.yaml"), wrong, 30.0, "4% and 5 px off");
  const std::string before = RunSample(Path("wrong.yaml"), "wrong.db");

  CommandResult r = RunTool("slamdb_calibrate", "--db " + Path("wrong.db") + " --out " +
                                                    Path("refined.yaml") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_GT(JsonNumber(r.output, "keyframes"), 10);
  EXPECT_GT(JsonNumber(r.output, "inliers"), 5000);
  const CameraFile refined = LoadCameraFile(Path("refined.yaml"));
  EXPECT_NEAR(refined.camera.fx, truth.fx, 0.01 * truth.fx);
  EXPECT_DOUBLE_EQ(refined.camera.fy, refined.camera.fx);  // Aspect kept: 1.
  EXPECT_NEAR(refined.camera.cx, truth.cx, 1.5);
  EXPECT_NEAR(refined.camera.cy, truth.cy, 1.5);
  EXPECT_EQ(refined.camera.width, truth.width);
  // Rendered without distortion: k1, k2 are refined (the default) and stay
  // near 0 (measured 0.0047).
  EXPECT_NEAR(refined.camera.k1, 0.0, 0.01);
  EXPECT_NEAR(refined.camera.k2, 0.0, 0.02);
  EXPECT_EQ(refined.camera.p1, 0.0);
  ASSERT_TRUE(refined.fps.has_value());
  EXPECT_NEAR(*refined.fps, 30.0, 0.1);

  // The refined camera makes the next run more accurate.
  const std::string after = RunSample(Path("refined.yaml"), "refined.db");
  const double ate_before = JsonNumber(before, "ate_rmse_m");
  const double ate_after = JsonNumber(after, "ate_rmse_m");
  EXPECT_LT(ate_after, 0.6 * ate_before) << before << after;

  // The table names the change and the next command; --fixed-principal-point
  // keeps cx, cy.
  r = RunTool("slamdb_calibrate", "--db " + Path("wrong.db") + " --out " + Path("fixed.yaml") +
                                      " --fixed-principal-point");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("fx                  400.000"));
  EXPECT_THAT(r.output, HasSubstr("next           slamdb_run --dataset"));
  const Camera fixed = LoadCameraFile(Path("fixed.yaml")).camera;
  EXPECT_EQ(fixed.cx, wrong.cx);
  EXPECT_EQ(fixed.cy, wrong.cy);
  EXPECT_NE(fixed.fx, wrong.fx);

  // slamdb_run --self-calibrate does both steps in one run. Its first pass
  // runs without recovery, so its map is not bit for bit the one above
  // (which recovery ran on), but the camera it refines and stores is the
  // same to well below a pixel, and the run as accurate.
  const CommandResult self = RunTool(
      "slamdb_run", "--dataset " + kSample + " --camera " + Path("wrong.yaml") + " --db " +
                        Path("self.db") + " --gt " + kSample + "/groundtruth.txt --summary-json " +
                        Path("self.json") + " --sequential --self-calibrate");
  ASSERT_EQ(self.exit_code, 0) << self.output;
  EXPECT_THAT(self.output, HasSubstr("self-calibration  pass 1 ("));
  {
    const Database db(Path("self.db"), Database::Mode::kReadOnly);
    const auto cameras = db.ReadCameras();
    ASSERT_EQ(cameras.size(), 1u);
    const Camera& stored = cameras.front().second;
    EXPECT_NEAR(stored.fx, refined.camera.fx, 0.05);
    EXPECT_NEAR(stored.cx, refined.camera.cx, 0.05);
    EXPECT_NEAR(stored.cy, refined.camera.cy, 0.05);
    EXPECT_NEAR(stored.fx, truth.fx, 0.01 * truth.fx);
  }
  std::ifstream self_json(Path("self.json"));
  const std::string self_summary(std::istreambuf_iterator<char>(self_json), {});
  EXPECT_LT(JsonNumber(self_summary, "ate_rmse_m"), 0.6 * ate_before);
  // The first pass's database is gone.
  for (const auto& e : fs::directory_iterator(dir_)) {
    EXPECT_EQ(e.path().string().find("calibration-pass"), std::string::npos) << e.path();
  }
}

// kitti00_200 with the dataset's camera (fx = fy = 718.856, no distortion)
// drifts in scale through the turn: the map grows by 7% (ATE 1.05 m), and
// COLMAP's own SIFT reconstruction of the turn with that camera fixed does
// the same. The rectified images keep some radial distortion: refined from
// slamdb's whole map, fx 717.3, k1 0.021, k2 -0.010 (COLMAP on its SIFT
// features of frames 80-140, fx fixed: k1 0.026, k2 -0.011), and the run
// with that camera has ATE 0.20 m (docs/usage.md). A camera refined from
// the first half alone (frames 0-99, --calibration-frames 100) must hold on
// the second half, which took no part in the calibration: the ATE of frames
// 100-199 (same Sim(3) as the whole run) is below the bound and below half
// the given camera's (measured 0.41 m against 1.21 m).
TEST_F(CalibrateToolTest, KittiCameraRefinedOnTheFirstHalfHoldsOnTheSecond) {
  const std::string seq = kShared + "/kitti00_200";
  if (!fs::exists(seq)) GTEST_SKIP() << "kitti00_200 not present";
  const std::string given = RunSequence(seq, seq + "/camera.yaml", "given.db");
  const std::string json = Path("refined.json");
  const CommandResult run = RunTool(
      "slamdb_run", "--dataset " + seq + " --db " + Path("refined.db") + " --gt " + seq +
                        "/groundtruth.txt --summary-json " + json +
                        " --sequential --self-calibrate --calibration-frames 100");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("self-calibration  pass 1 (100 frames)"));
  std::ifstream in(json);
  const std::string after(std::istreambuf_iterator<char>(in), {});
  std::cout << "given: " << given << "\nrefined on frames 0-99: " << after << "\n";
  {
    const Database db(Path("refined.db"), Database::Mode::kReadOnly);
    const auto cameras = db.ReadCameras();
    ASSERT_EQ(cameras.size(), 1u);
    const Camera& refined = cameras.front().second;
    // fx stays within 2% of the dataset's 718.856 (measured 724.3); k1 comes
    // out positive as from the whole map.
    EXPECT_NEAR(refined.fx, 718.856, 0.02 * 718.856);
    EXPECT_EQ(refined.fy, refined.fx);
    EXPECT_GT(refined.k1, 0.01);
    EXPECT_LT(refined.k1, 0.04);
    std::cout << "refined on frames 0-99: fx " << refined.fx << " k1 " << refined.k1
              << " k2 " << refined.k2 << "\n";
  }
  EXPECT_GE(JsonNumber(after, "online_tcr"), 0.99);
  EXPECT_LE(JsonNumber(after, "ate_rmse_m"), 0.85);

  const auto second_half_ate = [&](const std::string& db) {
    const CommandResult r = RunTool("slamdb_eval", "--db " + Path(db) + " --gt " + seq +
                                                       "/groundtruth.txt --frames 100:199 --json");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return JsonNumber(r.output, "ate_frame_range_rmse_m");
  };
  const double given_half = second_half_ate("given.db");
  const double refined_half = second_half_ate("refined.db");
  std::cout << "frames 100-199: ATE " << given_half << " m given, " << refined_half
            << " m refined on frames 0-99\n";
  EXPECT_LE(refined_half, 0.85);
  EXPECT_LT(refined_half, 0.5 * given_half);
}

// Without a camera file slamdb_run self-calibrates by default, and so takes
// --calibration-frames without --self-calibrate.
TEST_F(CalibrateToolTest, AGuessedCameraTakesCalibrationFramesAlone) {
  const std::string seq = Path("nocam");
  std::filesystem::create_directory(seq);
  std::filesystem::copy(kSample + "/images", seq + "/images",
                        std::filesystem::copy_options::recursive);
  std::filesystem::copy_file(kSample + "/rgb.txt", seq + "/rgb.txt");
  const CommandResult r =
      RunTool("slamdb_run", "--dataset " + seq + " --db " + Path("nocam.db") +
                                " --sequential --calibration-frames 120 --calibration-passes 1"
                                " --max-frames 150");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("pass 1 (120 frames)"));
  EXPECT_THAT(r.output, HasSubstr("camera         guessed, self-calibrated: "));
  // The sample initializes after frame 60: a pass that ends before makes no
  // map, and the summary does not call the guess calibrated.
  const CommandResult early =
      RunTool("slamdb_run", "--dataset " + seq + " --db " + Path("early.db") +
                                " --sequential --calibration-frames 40 --calibration-passes 1"
                                " --max-frames 50 --no-recovery");
  ASSERT_EQ(early.exit_code, 0) << early.output;
  EXPECT_THAT(early.output, HasSubstr("pass 1 failed (the pass made no map)"));
  EXPECT_THAT(early.output, HasSubstr("camera         guessed, self-calibration failed: "));
}

TEST_F(CalibrateToolTest, ErrorsAreOneLineAndLeaveNothing) {
  const std::string program = "slamdb_calibrate: error: ";
  const std::string out = Path("camera.yaml");

  CommandResult r = RunTool("slamdb_calibrate", "--db " + Path("missing.db") + " --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output, program + Path("missing.db") + ": no such file\n");

  // A run whose map has no keyframe.
  const std::string small = Path("small.db");
  {
    Database db(small, Database::Mode::kCreate);
    test::WriteSmallRunHeader(&db);
    for (frame_t f = 0; f < 4; ++f) db.WriteFrame(test::MakeFrameRecord(f, FrameStatus::kTracked));
    db.FinishWriting();
  }
  r = RunTool("slamdb_calibrate", "--db " + small + " --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output, program + small + ": map 0 (1 keyframe, 0 observations): too few poses\n");
  r = RunTool("slamdb_calibrate", "--db " + small + " --out " + out + " --map 3");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output, program + small + ": no map 3\n");
  EXPECT_THAT(Entries(), ::testing::ElementsAre("small.db"));  // No output, no temporary.

  r = RunTool("slamdb_calibrate", "--db " + small);
  EXPECT_EQ(r.exit_code, 2);
  r = RunTool("slamdb_run", "--resume " + small + " --self-calibrate");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("--resume excludes --self-calibrate"));
  r = RunTool("slamdb_run", "--dataset " + kSample + " --db " + Path("x.db") +
                                " --calibration-frames 50");
  EXPECT_EQ(r.exit_code, 2);
  // A camera file is given, so nothing self-calibrates by default.
  EXPECT_THAT(r.output, HasSubstr("--calibration-frames requires --self-calibrate"));
  r = RunTool("slamdb_run", "--dataset " + kSample + " --db " + Path("x.db") +
                                " --no-self-calibrate --calibration-frames 50");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("--no-self-calibrate excludes --calibration-frames"));
  r = RunTool("slamdb_run", "--dataset " + kSample + " --db " + Path("x.db") +
                                " --self-calibrate --calibration-frames 1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("--calibration-frames must be >= 2"));

  // An existing output is kept unless --overwrite.
  { std::ofstream(out) << "mine\n"; }
  r = RunTool("slamdb_calibrate", "--db " + small + " --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr(out));
  std::ifstream in(out);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "mine\n");
}

}  // namespace
}  // namespace slamdb
