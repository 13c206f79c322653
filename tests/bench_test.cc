// slamdb_bench end to end: the shipped sample and a blurred copy of it, with
// and without recovery; its figures against the databases it wrote; the
// user errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include "db/database.h"
#include "util/output_path.h"
#include "util/yaml.h"

#include "temp_dir_test.h"
#include "test_util.h"
#include "test_paths.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;

class BenchToolTest : public TempDirTest {
 protected:
  BenchToolTest() : TempDirTest("slamdb_bench_test_") {}

  CommandResult Bench(const std::string& args) const {
    return RunCommand(std::string(SLAMDB_TOOLS_DIR) + "/slamdb_bench " + args + " 2>&1");
  }

};

const std::string kData = std::string(SLAMDB_SOURCE_DIR) + "/data";

TEST_F(BenchToolTest, ComparesRecoveryOnAndOffAndMatchesTheDatabases) {
  const CommandResult r =
      Bench("--data " + kData + " --sequences synth_room --perturb "
            "synth_room:rotation:0:20:10 --max-frames 60 --work " + Path("work") +
            " --json " + Path("bench.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The human tables: a row per sequence and recovery setting, three times.
  for (const char* row : {"synth_room                 on", "synth_room                 off",
                                 "synth_room+rotation        on",
                                 "synth_room+rotation        off"}) {
    size_t n = 0;
    for (size_t at = r.output.find(row); at != std::string::npos;
         at = r.output.find(row, at + 1)) {
      ++n;
    }
    EXPECT_EQ(n, 3u) << row << "\n" << r.output;
  }
  EXPECT_NE(r.output.find("first10"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("db_KB/fr"), std::string::npos) << r.output;

  const std::string json_path = Path("bench.json");
  const YamlNode root = ParseYaml(ReadFileToString(json_path), json_path);
  EXPECT_EQ(root.Get("mode").AsString(), "sequential");
  const YamlNode& runs = root.Get("runs");
  ASSERT_EQ(runs.size(), 4u);
  for (size_t i = 0; i < runs.size(); ++i) {
    const YamlNode& run = runs[i];
    const std::string name = run.Get("sequence").AsString();
    const bool recovery = run.Get("recovery").AsBool();
    EXPECT_EQ(recovery, i % 2 == 0) << name;
    // Each figure is the database's.
    const std::string db_path =
        Path("work") + "/" + name + (recovery ? ".recovery.db" : ".no_recovery.db");
    const Database db(db_path, Database::Mode::kReadOnly);
    int tracked = 0, recovered = 0, keyframes = 0;
    const std::vector<FrameRow> rows = db.ReadFrames();
    for (const FrameRow& row : rows) {
      tracked += row.status == FrameStatus::kTracked;
      recovered += row.status == FrameStatus::kRecovered;
      keyframes += row.is_keyframe;
    }
    EXPECT_EQ(run.Get("frames").AsInt(), static_cast<int>(rows.size())) << name;
    EXPECT_EQ(run.Get("frames").AsInt(), 60) << name;
    EXPECT_EQ(run.Get("tracked").AsInt(), tracked) << name;
    EXPECT_EQ(run.Get("recovered").AsInt(), recovered) << name;
    EXPECT_EQ(run.Get("keyframes").AsInt(), keyframes) << name;
    if (!recovery) {
      EXPECT_EQ(recovered, 0) << name;
    }
    EXPECT_GT(run.Get("stage_extract_ms").AsDouble(), 0) << name;
    EXPECT_GT(run.Get("mapping_triangulation_ms_per_keyframe").AsDouble(), 0) << name;
    EXPECT_TRUE(run.GetOptionalDouble("ate_rmse_m").has_value()) << name;  // Both have ground truth.
    // Memory and disk: this run's database, and its own peak RSS.
    EXPECT_EQ(run.Get("db_bytes").AsDouble(), static_cast<double>(fs::file_size(db_path)))
        << name;
    EXPECT_NEAR(run.Get("db_bytes_per_frame").AsDouble(),
                static_cast<double>(fs::file_size(db_path)) / 60, 1e-6) << name;
    if (run.GetString("peak_rss_bytes") != "null") {  // Null without /proc.
      EXPECT_GT(run.GetDouble("peak_rss_bytes"), 10 << 20) << name;
    }
  }
  // The rotation before the sample is lost online and recovered.
  EXPECT_EQ(runs[2].Get("sequence").AsString(), "synth_room+rotation");
  EXPECT_GT(runs[2].Get("recovered").AsInt(), 10) << r.output;
  EXPECT_EQ(runs[2].Get("tracked").AsInt(), runs[3].Get("tracked").AsInt()) << r.output;
  EXPECT_TRUE(fs::exists(Path("work") + "/sequences/synth_room+rotation/perturbations.json"));
}

// --baseline-bin with this build's own tools: in --sequential both runs give
// the same figures, read back from the child's summary JSON.
TEST_F(BenchToolTest, BaselineBuildRunsTheSameAndIsCompared) {
  const CommandResult r =
      Bench("--data " + kData + " --sequences synth_room --max-frames 40 --work " + Path("work") +
            " --baseline-bin " + SLAMDB_TOOLS_DIR + " --json " + Path("bench.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("synth_room                 on  baseline"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("synth_room                 off this/base"), std::string::npos)
      << r.output;
  const YamlNode root = ParseYaml(ReadFileToString(Path("bench.json")), "bench.json");
  const YamlNode& runs = root.Get("runs");
  ASSERT_EQ(runs.size(), 2u);
  for (size_t i = 0; i < runs.size(); ++i) {
    const YamlNode& run = runs[i];
    const YamlNode& base = run.Get("baseline");
    EXPECT_EQ(base.Get("frames").AsInt(), 40);
    for (const char* key : {"online_tcr", "overall_tcr", "ate_rmse_m"}) {
      EXPECT_NEAR(base.GetDouble(key), run.GetDouble(key), 1e-9) << key;
    }
    EXPECT_GT(base.GetDouble("mean_track_ms"), 0);
    EXPECT_GT(base.GetDouble("stage_extract_ms"), 0);
    const std::string prefix = Path("work") + "/synth_room" +
                               (run.GetBool("recovery") ? ".recovery" : ".no_recovery") +
                               ".baseline";
    EXPECT_TRUE(fs::exists(prefix + ".db")) << prefix;
    EXPECT_TRUE(fs::exists(prefix + ".log")) << prefix;
  }
}

TEST_F(BenchToolTest, AFailingBaselineIsOneLineNamingItsLog) {
  fs::create_directories(Path("bin"));
  const std::string fake = Path("bin") + "/slamdb_run";
  std::ofstream(fake) << "#!/bin/sh\necho boom\nexit 3\n";
  fs::permissions(fake, fs::perms::owner_all);
  const CommandResult r =
      Bench("--data " + kData + " --sequences synth_room --max-frames 10 --work " + Path("work") +
            " --baseline-bin " + Path("bin") + " --json " + Path("out.json"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  const std::string log = Path("work") + "/synth_room.recovery.baseline.log";
  EXPECT_NE(r.output.find("slamdb_bench: error: baseline slamdb_run failed (exit code 3); see " +
                          log),
            std::string::npos)
      << r.output;
  EXPECT_NE(ReadFileToString(log).find("boom"), std::string::npos);
  EXPECT_FALSE(fs::exists(Path("out.json")));
}

TEST_F(BenchToolTest, UserErrorsAreOneLineAndWriteNoJson) {
  auto expect_error = [&](const std::string& args, int code, const std::string& names) {
    const CommandResult r = Bench(args + " --json " + Path("out.json"));
    EXPECT_EQ(r.exit_code, code) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(names), std::string::npos) << r.output;
    if (code == 1) {
      EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    }
    EXPECT_FALSE(fs::exists(Path("out.json"))) << args;
  };
  const std::string work = " --work " + Path("work");
  expect_error("--data " + Path("missing") + work, 1, Path("missing"));
  expect_error("--data " + kData + " --sequences nothing_here" + work, 1, "nothing_here");
  expect_error("--data " + kData + " --sequences synth_room --perturb synth_room:melt:0:5" + work,
               1, "melt");
  expect_error("--data " + kData + " --mode fast" + work, 2, "--mode");
  expect_error("--data " + kData + " --baseline-bin " + Path("missing") + work, 1,
               Path("missing") + ": no executable slamdb_run");
}

}  // namespace
}  // namespace slamdb
