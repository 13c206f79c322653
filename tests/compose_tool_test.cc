// Runs the built slamdb_compose on a small sequence rendered by slamdb_synth:
// frames, timestamps, images (byte for byte, backward ranges reversed),
// ground truth following the source frames, composition.json, and the user
// errors (exit code, one-line message naming the problem, no output left).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "io/dataset.h"
#include "io/trajectory.h"
#include "temp_dir_test.h"
#include "test_paths.h"
#include "util/output_path.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;

struct ToolRun {
  int exit_code = -1;
  std::string out, err;
};

std::string Quote(const std::string& s) { return "'" + s + "'"; }

// Every value of "key": NUMBER in a JsonWriter document, in order.
std::vector<double> JsonNumbers(const std::string& json,
                                const std::string& key) {
  std::vector<double> values;
  const std::regex pattern("\"" + key + "\": (-?[0-9.eE+-]+)");
  for (auto it = std::sregex_iterator(json.begin(), json.end(), pattern);
       it != std::sregex_iterator(); ++it) {
    values.push_back(std::stod((*it)[1].str()));
  }
  return values;
}

class ComposeToolTest : public TempDirTest {
 protected:
  ComposeToolTest() : TempDirTest("slamdb_compose_test_") {}

  void SetUp() override {
    TempDirTest::SetUp();
    ASSERT_EQ(Run("slamdb_synth", "--out " + Quote(Path("seq")) +
                                      " --frames 12 --width 160 --height 120")
                  .exit_code,
              0);
  }

  // Runs a built tool with stdout and stderr captured.
  ToolRun Run(const std::string& tool, const std::string& args) {
    const std::string out = Path("stdout.txt"), err = Path("stderr.txt");
    const std::string command = Quote(std::string(SLAMDB_TOOLS_DIR) + "/" +
                                      tool) +
                                " " + args + " >" + Quote(out) + " 2>" +
                                Quote(err);
    const int status = std::system(command.c_str());
    ToolRun run;
    run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    run.out = ReadFileToString(out);
    run.err = ReadFileToString(err);
    return run;
  }

  ToolRun Compose(const std::string& in, const std::string& out,
                  const std::string& ranges, const std::string& extra = "") {
    return Run("slamdb_compose", "--in " + Quote(in) + " --out " + Quote(out) +
                                     " --ranges " + Quote(ranges) + extra);
  }

  // Entries of the test folder named `name` or a temporary sibling of it.
  int EntriesStartingWith(const std::string& name) const {
    int n = 0;
    for (const auto& e : fs::directory_iterator(dir_)) {
      if (e.path().filename().string().rfind(name, 0) == 0) ++n;
    }
    return n;
  }
};

TEST_F(ComposeToolTest, ForwardBackwardForwardFollowsTheSourceFrames) {
  const ToolRun run = Compose(Path("seq"), Path("out"), "0:11,10:0,1:11");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(run.out.rfind("slamdb_compose: 34 output frames from 12 input "
                          "frames (3 ranges) in " +
                              Path("out") + " (",
                          0),
            0u)
      << run.out;
  std::vector<int> sources;
  for (int i = 0; i <= 11; ++i) sources.push_back(i);
  for (int i = 10; i >= 0; --i) sources.push_back(i);
  for (int i = 1; i <= 11; ++i) sources.push_back(i);

  const Dataset in = OpenDataset(Path("seq"));
  const Dataset out = OpenDataset(Path("out"));
  ASSERT_EQ(out.frames.size(), sources.size());
  ASSERT_TRUE(out.camera.has_value());
  EXPECT_EQ(out.camera->camera.width, 160);
  EXPECT_EQ(out.camera->camera.height, 120);
  const double period = 1.0 / 30;
  const double t0 = in.frames[0].timestamp;
  for (size_t k = 0; k < sources.size(); ++k) {
    EXPECT_NEAR(out.frames[k].timestamp, t0 + k * period, 1e-6) << k;
    if (k > 0) {
      EXPECT_NEAR(out.frames[k].timestamp - out.frames[k - 1].timestamp,
                  period, 2e-6)
          << k;
    }
    // Byte for byte the source frame's file: the backward range (output
    // 12..22) shows input 10..0.
    EXPECT_EQ(ReadFileToString(out.ImagePath(k)),
              ReadFileToString(in.ImagePath(sources[k])))
        << "output frame " << k << " source " << sources[k];
  }
  // Neighbouring frames differ, so the checks above see the order.
  EXPECT_NE(ReadFileToString(in.ImagePath(10)),
            ReadFileToString(in.ImagePath(11)));

  const std::vector<StampedPose> gt_in = ReadTumTrajectory(in.groundtruth_path);
  ASSERT_FALSE(out.groundtruth_path.empty());
  const std::vector<StampedPose> gt = ReadTumTrajectory(out.groundtruth_path);
  ASSERT_EQ(gt.size(), sources.size());
  for (size_t k = 0; k < gt.size(); ++k) {
    EXPECT_NEAR(gt[k].timestamp, out.frames[k].timestamp, 1e-9) << k;
    const Rigid3d& expected = gt_in[sources[k]].world_from_cam;
    EXPECT_LT((gt[k].world_from_cam.translation - expected.translation).norm(),
              1e-8)
        << k;
    EXPECT_LT(gt[k].world_from_cam.rotation.angularDistance(expected.rotation),
              1e-8)
        << k;
  }

  const std::string json = ReadFileToString(Path("out/composition.json"));
  const std::vector<double> json_sources = JsonNumbers(json, "source_index");
  ASSERT_EQ(json_sources.size(), sources.size());
  for (size_t k = 0; k < sources.size(); ++k) {
    EXPECT_EQ(json_sources[k], sources[k]) << k;
  }
  EXPECT_EQ(JsonNumbers(json, "output_frames"), std::vector<double>{34});
  EXPECT_EQ(JsonNumbers(json, "output_first"),
            (std::vector<double>{0, 12, 23}));
  const std::string readme = ReadFileToString(Path("out/README.txt"));
  EXPECT_NE(readme.find(Path("seq")), std::string::npos) << readme;
  EXPECT_NE(readme.find("--ranges 0:11,10:0,1:11"), std::string::npos)
      << readme;
  EXPECT_EQ(EntriesStartingWith("out"), 1);
}

TEST_F(ComposeToolTest, FramesWithoutGroundTruthGetNoRow) {
  fs::copy(Path("seq"), Path("partial"), fs::copy_options::recursive);
  const std::vector<StampedPose> gt_in =
      ReadTumTrajectory(Path("seq/groundtruth.txt"));
  std::vector<StampedPose> kept;
  for (size_t i = 0; i < gt_in.size(); ++i) {
    if (i < 3 || i > 5) kept.push_back(gt_in[i]);  // Frames 3-5 have none.
  }
  WriteTumTrajectory(Path("partial/groundtruth.txt"), kept);

  ASSERT_EQ(Compose(Path("partial"), Path("out"), "7:2,4:4").exit_code, 0);
  // Output 0..5 show 7..2 (3, 4, 5 without a row), output 6 shows 4.
  const Dataset out = OpenDataset(Path("out"));
  const std::vector<StampedPose> gt = ReadTumTrajectory(out.groundtruth_path);
  ASSERT_EQ(gt.size(), 3u);
  const int expected_output[] = {0, 1, 5};
  const int expected_source[] = {7, 6, 2};
  for (int j = 0; j < 3; ++j) {
    EXPECT_NEAR(gt[j].timestamp, out.frames[expected_output[j]].timestamp,
                1e-9);
    EXPECT_LT((gt[j].world_from_cam.translation -
               gt_in[expected_source[j]].world_from_cam.translation)
                  .norm(),
              1e-8);
  }
  const std::string json = ReadFileToString(Path("out/composition.json"));
  EXPECT_EQ(JsonNumbers(json, "groundtruth_rows"), std::vector<double>{3});
}

TEST_F(ComposeToolTest, UserErrorsNameTheProblemAndLeaveNoOutput) {
  fs::copy(Path("seq"), Path("nocam"), fs::copy_options::recursive);
  fs::remove(Path("nocam/camera.yaml"));
  struct Case {
    std::string in, ranges, expected;
  };
  const std::vector<Case> cases = {
      {Path("missing"), "0:3", Path("missing")},
      {Path("nocam"), "0:3", "camera"},
      {Path("seq"), "5", "range '5'"},
      {Path("seq"), "a:b", "range 'a:b'"},
      {Path("seq"), "0:3,-1:3", "range '-1:3'"},
      {Path("seq"), "0:11,3:12", "range '3:12'"},
      {Path("seq"), "0:3,", "ranges '0:3,'"},
  };
  for (const Case& c : cases) {
    const ToolRun run = Compose(c.in, Path("out"), c.ranges);
    EXPECT_EQ(run.exit_code, 1) << c.ranges << ": " << run.err;
    EXPECT_NE(run.err.find(c.expected), std::string::npos)
        << c.ranges << ": " << run.err;
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
    EXPECT_EQ(EntriesStartingWith("out"), 0) << c.ranges;
  }
  const ToolRun outside = Compose(Path("seq"), Path("out"), "0:11,3:12");
  EXPECT_NE(outside.err.find("12 frames"), std::string::npos) << outside.err;

  // No --ranges: a usage error.
  EXPECT_EQ(Run("slamdb_compose", "--in " + Quote(Path("seq")) + " --out " +
                                      Quote(Path("out")))
                .exit_code,
            2);
  EXPECT_EQ(EntriesStartingWith("out"), 0);

  // An existing output is kept unless --overwrite.
  fs::create_directory(Path("out"));
  { std::ofstream(Path("out/keep.txt")) << "old"; }
  const ToolRun exists = Compose(Path("seq"), Path("out"), "0:3");
  EXPECT_EQ(exists.exit_code, 1);
  EXPECT_NE(exists.err.find(Path("out")), std::string::npos) << exists.err;
  EXPECT_EQ(std::count(exists.err.begin(), exists.err.end(), '\n'), 1);
  EXPECT_TRUE(fs::exists(Path("out/keep.txt")));
  EXPECT_EQ(EntriesStartingWith("out"), 1);
  ASSERT_EQ(Compose(Path("seq"), Path("out"), "0:3", " --overwrite").exit_code,
            0);
  EXPECT_FALSE(fs::exists(Path("out/keep.txt")));
  EXPECT_EQ(OpenDataset(Path("out")).frames.size(), 4u);
  EXPECT_EQ(EntriesStartingWith("out"), 1);
}

}  // namespace
}  // namespace slamdb
