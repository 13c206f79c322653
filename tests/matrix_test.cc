// slamdb_matrix end to end: the shipped sample blurred, with and without
// recovery; its figures against each run's own summary JSON, database and
// slamdb_eval; --jobs not changing them; a baseline build that is the same
// build not worse; a failing slamdb_run shown in the table; the user
// errors; and one cell of kitti00_200 when ../shared/data is there.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "db/database.h"
#include "util/output_path.h"
#include "util/yaml.h"

#include "temp_dir_test.h"
#include "test_paths.h"
#include "test_util.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;

const std::string kData = std::string(SLAMDB_SOURCE_DIR) + "/data";

class MatrixToolTest : public TempDirTest {
 protected:
  MatrixToolTest() : TempDirTest("slamdb_matrix_test_") {}

  // stdout alone (the table); stderr has the progress lines.
  CommandResult Matrix(const std::string& args) const {
    return RunCommand(std::string(SLAMDB_TOOLS_DIR) + "/slamdb_matrix " + args + " 2>" +
                      Path("stderr.txt"));
  }
  CommandResult MatrixWithErrors(const std::string& args) const {
    return RunCommand(std::string(SLAMDB_TOOLS_DIR) + "/slamdb_matrix " + args + " 2>&1");
  }
  YamlNode Json(const std::string& name) const {
    return ParseYaml(ReadFileToString(Path(name)), name);
  }
};

std::string Fixed(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

// The frames of `db_path` the tracker did not track.
int64_t UntrackedFrames(const std::string& db_path) {
  const Database db(db_path, Database::Mode::kReadOnly);
  int64_t n = 0;
  for (const FrameRow& row : db.ReadFrames()) n += row.status != FrameStatus::kTracked;
  return n;
}

TEST_F(MatrixToolTest, BlurredSampleGivesEachRunsOwnFigures) {
  const std::string args = "--data " + kData +
                           " --sequences synth_room --kinds none,blur --strengths 2 --seeds 0 "
                           "--work " + Path("work");
  const CommandResult r =
      Matrix(args + " --jobs 2 --markdown " + Path("t.md") + " --json " + Path("a.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output << ReadTextFile(Path("stderr.txt"));
  EXPECT_EQ(ReadTextFile(Path("t.md")), r.output);  // The table, also printed.
  const YamlNode root = Json("a.json");
  const YamlNode& cells = root.Get("cells");
  ASSERT_EQ(cells.size(), 2u);
  EXPECT_EQ(cells[0].GetString("kind"), "none");
  EXPECT_EQ(cells[0].Get("specs").size(), 0u);
  const YamlNode& blur = cells[1];
  EXPECT_EQ(blur.GetString("kind"), "blur");
  EXPECT_EQ(blur.GetInt("strength"), 2);
  EXPECT_FALSE(blur.GetBool("uses_seed"));
  // The spec's output frames are where slamdb_perturb put them.
  const YamlNode& spec = blur.Get("specs")[0];
  const std::string seq_dir = Path("work") + "/sequences/synth_room.blur.s2.seed0";
  const YamlNode perturbations =
      ParseYaml(ReadFileToString(seq_dir + "/perturbations.json"), "perturbations.json");
  const YamlNode& segment = perturbations.Get("segments")[0];
  EXPECT_EQ(perturbations.Get("specs")[0].AsString(), spec.GetString("spec"));
  EXPECT_EQ(spec.GetInt("first_output_frame"), segment.GetInt("output_first"));
  EXPECT_EQ(spec.GetInt("last_output_frame"),
            segment.GetInt("output_first") + segment.GetInt("output_count") - 1);

  for (size_t c = 0; c < cells.size(); ++c) {
    const YamlNode& runs = cells[c].Get("runs");
    ASSERT_EQ(runs.size(), 2u);
    for (size_t i = 0; i < runs.size(); ++i) {
      const YamlNode& run = runs[i];
      const bool recovery = run.GetBool("recovery");
      EXPECT_EQ(recovery, i == 0);
      ASSERT_FALSE(run.GetBool("failed")) << run.GetString("error");
      // The figures are the run's own summary's.
      const YamlNode summary = ParseYaml(ReadFileToString(run.GetString("summary_json")), "s");
      for (const char* key : {"frames", "online_tcr", "overall_tcr", "maps", "maps_at_end",
                              "ate_rmse_m", "ate_global_rmse_m", "window_scale_ratio",
                              "recovered"}) {
        EXPECT_EQ(run.GetString(key), summary.GetString(key)) << key;
      }
      EXPECT_EQ(run.GetInt("frames"), 150);
      if (!recovery) {
        EXPECT_EQ(run.GetInt("recovered"), 0);
      }
      // The lost stretches cover the database's untracked frames.
      const std::string db = run.GetString("db");
      int64_t in_stretches = 0;
      for (size_t k = 0; k < run.Get("lost_stretches").size(); ++k) {
        const YamlNode& s = run.Get("lost_stretches")[k];
        in_stretches += s.GetInt("last") - s.GetInt("first") + 1;
      }
      EXPECT_EQ(in_stretches, UntrackedFrames(db));
      EXPECT_EQ(run.GetInt("untracked"), in_stretches);
      // Each map's ATE is slamdb_eval's.
      const CommandResult eval = RunSlamdbTool(
          "slamdb_eval", "--db " + db + " --gt " + kData + "/synth_room/groundtruth.txt --json");
      ASSERT_EQ(eval.exit_code, 0) << eval.output;
      const YamlNode e = ParseYaml(eval.output, "eval");
      ASSERT_EQ(run.Get("map_ate").size(), e.Get("maps").size());
      for (size_t m = 0; m < e.Get("maps").size(); ++m) {
        EXPECT_EQ(run.Get("map_ate")[m].GetInt("map_id"), e.Get("maps")[m].GetInt("map_id"));
        EXPECT_NEAR(run.Get("map_ate")[m].GetDouble("ate_rmse_m"),
                    e.Get("maps")[m].GetDouble("ate_rmse_m"), 1e-12);
      }
    }
  }
  // Blur of sigma 12 px over 45 frames loses frames inside it.
  const YamlNode& off = blur.Get("runs")[1];
  bool lost_in_blur = false;
  for (size_t k = 0; k < off.Get("lost_stretches").size(); ++k) {
    const YamlNode& s = off.Get("lost_stretches")[k];
    lost_in_blur |= s.GetInt("first") <= spec.GetInt("last_output_frame") &&
                    s.GetInt("last") >= spec.GetInt("first_output_frame");
  }
  EXPECT_TRUE(lost_in_blur);
  // The table row has the figures as the JSON has them.
  const std::string row = "| synth_room | blur | 2 | `" + spec.GetString("spec") + "` @" +
                          std::to_string(spec.GetInt("first_output_frame")) + "-" +
                          std::to_string(spec.GetInt("last_output_frame")) + " | 0 (fixed) | " +
                          Fixed("%.3f", blur.Get("runs")[0].GetDouble("online_tcr")) + " | " +
                          Fixed("%.3f", off.GetDouble("online_tcr")) + " | " +
                          Fixed("%.3f", blur.Get("runs")[0].GetDouble("overall_tcr")) + " | " +
                          Fixed("%.3f", off.GetDouble("overall_tcr")) + " |";
  EXPECT_NE(r.output.find(row), std::string::npos) << row << "\n" << r.output;
  EXPECT_EQ(r.output.find("worse beyond noise"), std::string::npos) << r.output;

  // One job at a time, reusing the perturbed sequence: the same figures.
  const fs::file_time_type made = fs::last_write_time(seq_dir + "/perturbations.json");
  const CommandResult again = Matrix(args + " --jobs 1 --json " + Path("b.json"));
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_EQ(fs::last_write_time(seq_dir + "/perturbations.json"), made);
  const YamlNode b = Json("b.json");
  for (size_t c = 0; c < cells.size(); ++c) {
    for (size_t i = 0; i < 2; ++i) {
      const YamlNode& x = cells[c].Get("runs")[i];
      const YamlNode& y = b.Get("cells")[c].Get("runs")[i];
      for (const char* key : {"online_tcr", "overall_tcr", "maps", "ate_global_rmse_m",
                              "untracked"}) {
        EXPECT_EQ(x.GetString(key), y.GetString(key)) << key;
      }
    }
  }
}

TEST_F(MatrixToolTest, TheSameBuildAsBaselineIsNotWorse) {
  const CommandResult r = Matrix("--data " + kData +
                                 " --sequences synth_room --kinds none --recovery on --seeds 0 "
                                 "--baseline-bin " + SLAMDB_TOOLS_DIR + " --json " +
                                 Path("a.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output << ReadTextFile(Path("stderr.txt"));
  EXPECT_NE(r.output.find("Baseline build (" + std::string(SLAMDB_TOOLS_DIR) + "):"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("\n0 cells worse beyond noise\n"), std::string::npos) << r.output;
  const YamlNode root = Json("a.json");
  const YamlNode& runs = root.Get("cells")[0].Get("runs");
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].GetString("build"), "this");
  EXPECT_EQ(runs[1].GetString("build"), "baseline");
  for (const char* key : {"online_tcr", "overall_tcr", "ate_global_rmse_m"}) {
    EXPECT_EQ(runs[0].GetString(key), runs[1].GetString(key)) << key;  // --sequential.
  }
}

TEST_F(MatrixToolTest, AFailingRunIsInTheTableAndTheExitCode) {
  fs::create_directories(Path("bin"));
  fs::create_symlink(std::string(SLAMDB_TOOLS_DIR) + "/slamdb_perturb", Path("bin/slamdb_perturb"));
  const std::string fake = Path("bin/slamdb_run");
  std::ofstream(fake) << "#!/bin/sh\necho boom\nexit 3\n";
  fs::permissions(fake, fs::perms::owner_all);
  const CommandResult r = Matrix("--data " + kData +
                                 " --sequences synth_room --kinds none --recovery off --bin " +
                                 Path("bin") + " --work " + Path("work") + " --markdown " +
                                 Path("t.md") + " --json " + Path("a.json"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  const std::string log = Path("work") + "/runs/synth_room.none.seed0.off.log";
  EXPECT_NE(r.output.find("| synth_room | none | - | - | 0 (fixed) | **failed** |"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("slamdb_run failed (exit code 3); see " + log), std::string::npos)
      << r.output;
  EXPECT_NE(ReadTextFile(log).find("boom"), std::string::npos);
  EXPECT_TRUE(Json("a.json").Get("cells")[0].Get("runs")[0].GetBool("failed"));
  EXPECT_NE(ReadTextFile(Path("stderr.txt")).find("1 of 1 runs failed"), std::string::npos);
}

TEST_F(MatrixToolTest, BadInputsAreOneLineErrorsAndWriteNothing) {
  const std::string out = " --markdown " + Path("t.md") + " --json " + Path("a.json");
  const std::string sample = "--data " + kData + " --sequences synth_room";
  const struct {
    std::string args;
    std::string message;
  } cases[] = {
      {"--data " + Path("nothing"), Path("nothing") + ": no such folder (--data)"},
      {"--data " + kData + " --sequences synth_room,nope", kData + "/nope: no such sequence"},
      {sample + " --kinds blur,smoke", "unknown kind 'smoke' in 'smoke'"},
      {sample + " --kinds blur+blur", "kind 'blur+blur' names 'blur' twice"},
      {sample + " --strengths 0", "--strengths: bad value '0'"},
      {sample + " --seeds x", "--seeds: bad value 'x'"},
      {sample + " --recovery maybe", "--recovery: bad value 'maybe'"},
      {sample + " --jobs 0", "--jobs must be at least 1"},
      {sample + " --bin " + Path(""), ": no executable slamdb_run in the folder (--bin)"},
      {sample + " --baseline-bin " + Path(""),
       ": no executable slamdb_run in the folder (--baseline-bin)"},
      {sample + " --config " + Path("none.yaml"), Path("none.yaml") + ": no such file (--config)"},
      {"--data " + kData + " --sequences synth_room,synth_room",
       "--sequences names synth_room twice"},
  };
  for (const auto& c : cases) {
    const CommandResult r = MatrixWithErrors(c.args + out);
    EXPECT_NE(r.exit_code, 0) << c.args;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find("slamdb_matrix: error: "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.message << "\n" << r.output;
    EXPECT_FALSE(fs::exists(Path("t.md"))) << c.args;
    EXPECT_FALSE(fs::exists(Path("a.json"))) << c.args;
  }
}

// kitti00_200 with moving_object_bench.sh's object (0.35 of the width for
// 3 s), strength 1, without recovery: one run. Its rgb.txt steps 0.1036 s
// (9.65 Hz; camera.yaml's fps 10 is nominal), so 3 s are 29 frames.
TEST_F(MatrixToolTest, KittiObjectCell) {
  const std::string shared = SLAMDB_SHARED_DATA_DIR;
  if (!IsDirectory(shared + "/kitti00_200")) GTEST_SKIP() << "kitti00_200 not present";
  const CommandResult r = Matrix("--data " + shared +
                                 " --sequences kitti00_200 --kinds object --strengths 1 --seeds 0 "
                                 "--recovery off --json " + Path("a.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output << ReadTextFile(Path("stderr.txt"));
  const YamlNode root = Json("a.json");
  const YamlNode& cell = root.Get("cells")[0];
  EXPECT_EQ(cell.Get("specs")[0].GetString("spec"), "object:80:29:0.35");
  const YamlNode& run = cell.Get("runs")[0];
  ASSERT_FALSE(run.GetBool("failed")) << run.GetString("error");
  EXPECT_EQ(run.GetInt("frames"), 200);
  EXPECT_GT(run.GetDouble("online_tcr"), 0.5);
  EXPECT_NE(run.GetString("ate_global_rmse_m"), "null");
  // The temporary work folder is gone: the paths it named do not exist.
  EXPECT_FALSE(fs::exists(run.GetString("db")));
}

}  // namespace
}  // namespace slamdb
