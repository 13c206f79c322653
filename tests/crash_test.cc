// Crash safety of slamdb_run's database: the tool is killed with SIGKILL at
// random moments of a threaded run on a real sequence (vamr_desk, skipped
// when ../shared/data is absent); every time the file must pass
// PRAGMA integrity_check, hold whole frames only (row, keypoints and
// descriptors together) numbered from 0 without a gap, and miss at most the
// frames of the last commit batch (database.batch_frames = 10) behind the
// last frame the run had logged. And a killed run resumed with
// `slamdb_run --resume` ends as the same run left alone.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <iostream>
#include <cstdio>
#include <filesystem>
#include <random>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "db/database.h"
#include "util/output_path.h"
#include "util/yaml.h"

#include "test_util.h"
#include "test_paths.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;

constexpr int kBatchFrames = 10;  // config/slamdb.yaml database.batch_frames

// Starts `argv` with stderr (and stdout) into `log_path`; returns its pid.
pid_t Spawn(const std::vector<std::string>& argv, const std::string& log_path) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) _exit(127);
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  return pid;
}

// The highest frame id of the "debug: frame N:" lines (logged before the
// frame is handed to the writer); -1 when none.
int LastLoggedFrame(const std::string& log) {
  static const std::regex line(R"(: debug: frame (\d+):)");
  int last = -1;
  for (std::sregex_iterator it(log.begin(), log.end(), line), end; it != end; ++it) {
    last = std::max(last, std::stoi((*it)[1]));
  }
  return last;
}

TEST(CrashTest, KilledRunsLeaveWholeCommittedFramesOnly) {
  const std::string seq = std::string(SLAMDB_SHARED_DATA_DIR) + "/vamr_desk";
  if (!fs::exists(seq)) GTEST_SKIP() << seq << " is absent";
  const fs::path dir = fs::temp_directory_path() /
                       ("slamdb_crash_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  // Fixed seed: the kill moments are the same on every run of the test.
  std::mt19937 rng(20261213);
  std::uniform_int_distribution<int> delay_ms(300, 5000);
  const int kKills = 8;
  int killed_mid_run = 0;
  for (int k = 0; k < kKills; ++k) {
    const std::string db = (dir / ("run" + std::to_string(k) + ".db")).string();
    const std::string log = (dir / ("run" + std::to_string(k) + ".log")).string();
    const int ms = delay_ms(rng);
    const pid_t pid = Spawn({std::string(SLAMDB_TOOLS_DIR) + "/slamdb_run", "--dataset", seq,
                             "--db", db, "--max-frames", "300", "--log-level", "debug"},
                            log);
    ASSERT_GT(pid, 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(ms));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    const bool was_killed = WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
    killed_mid_run += was_killed;
    const int last_logged = LastLoggedFrame(ReadFileToString(log));
    SCOPED_TRACE("kill " + std::to_string(k) + " after " + std::to_string(ms) +
                 " ms, last frame logged " + std::to_string(last_logged));
    if (!fs::exists(db)) {
      // Killed before the database was made (while checking the inputs).
      EXPECT_EQ(last_logged, -1);
      continue;
    }
    const Database reader(db, Database::Mode::kReadOnly);
    EXPECT_EQ(reader.IntegrityCheck(), "ok");
    const std::vector<FrameRow> rows = reader.ReadFrames();
    for (size_t i = 0; i < rows.size(); ++i) {
      ASSERT_EQ(rows[i].frame_id, static_cast<frame_t>(i)) << "a gap in the frames";
      const std::optional<FrameRecord> record = reader.ReadFrameRecord(rows[i].frame_id);
      ASSERT_TRUE(record.has_value());
      EXPECT_EQ(static_cast<int>(record->keypoints.size()), rows[i].num_keypoints);
      EXPECT_EQ(record->descriptors.size(), record->keypoints.size() * 32);
    }
    const int committed = static_cast<int>(rows.size());
    std::printf("kill %d after %d ms: %s, last frame logged %d, %d frames committed\n", k, ms,
                was_killed ? "killed" : "had finished", last_logged, committed);
    // Frames 0 .. last_logged - 1 were handed to the writer before the kill.
    EXPECT_GE(committed, last_logged - kBatchFrames);
    const std::optional<RunInfo> run = reader.ReadRun();
    ASSERT_TRUE(run.has_value());
    if (was_killed) {
      EXPECT_TRUE(run->finished_at.empty()) << "a killed run is not finished";
    } else {
      EXPECT_EQ(committed, 300);  // It ended before the kill.
    }
  }
  // The kills must land inside runs, or the test tests nothing.
  EXPECT_GE(killed_mid_run, kKills / 2);
  fs::remove_all(dir);
}

// While slamdb_run writes (threaded, WAL), the sqlite3 CLI and slamdb_report
// read the same file: the frame count grows, no reader is refused.
TEST(CrashTest, ReadersFollowARunningSlam) {
  const std::string seq = std::string(SLAMDB_SHARED_DATA_DIR) + "/vamr_desk";
  if (!fs::exists(seq)) GTEST_SKIP() << seq << " is absent";
  const fs::path dir = fs::temp_directory_path() /
                       ("slamdb_readers_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string db = (dir / "run.db").string();
  const pid_t pid = Spawn({std::string(SLAMDB_TOOLS_DIR) + "/slamdb_run", "--dataset", seq,
                           "--db", db, "--max-frames", "400"},
                          (dir / "run.log").string());
  ASSERT_GT(pid, 0);
  std::vector<int> counts;
  bool report_made = false;
  for (int i = 0; i < 600 && (counts.size() < 6 || !report_made); ++i) {  // <= 60 s.
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (waitpid(pid, nullptr, WNOHANG) == pid) break;
    if (!fs::exists(db)) continue;
    const CommandResult r = RunCommand(std::string(SLAMDB_SQLITE3_CLI) + " " + db +
                                       " 'SELECT count(*) FROM frames' 2>&1");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const int n = std::stoi(r.output);
    if (n > 0 && (counts.empty() || n > counts.back())) counts.push_back(n);
    if (!report_made && n > 50) {
      const CommandResult rep = RunCommand(std::string(SLAMDB_TOOLS_DIR) + "/slamdb_report --db " +
                                           db + " --out " + (dir / "live.html").string() + " 2>&1");
      ASSERT_EQ(rep.exit_code, 0) << rep.output;
      report_made = true;
    }
  }
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  EXPECT_GE(counts.size(), 3u) << "the readers saw the run grow";
  EXPECT_TRUE(report_made);
  EXPECT_TRUE(fs::exists(dir / "live.html"));
  fs::remove_all(dir);
}

// The summary figure `key` of a --summary-json file.
double SummaryValue(const std::string& path, const std::string& key) {
  return ParseYaml(ReadFileToString(path), path).GetDouble(key);
}

// A sequential run killed after 100 committed frames and resumed ends with
// the completeness and ATE of the same run left alone (within 5%).
TEST(CrashTest, ResumedRunMatchesAnUninterruptedOne) {
  const std::string seq = std::string(SLAMDB_SHARED_DATA_DIR) + "/vamr_desk";
  if (!fs::exists(seq)) GTEST_SKIP() << seq << " is absent";
  const fs::path dir = fs::temp_directory_path() /
                       ("slamdb_resume_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string tool = std::string(SLAMDB_TOOLS_DIR) + "/slamdb_run";
  const std::string common = " --sequential --max-frames 300 --gt " + seq + "/groundtruth.txt";
  const std::string full_db = (dir / "full.db").string();
  const CommandResult full = RunCommand(tool + " --dataset " + seq + " --db " + full_db +
                                        common + " --summary-json " +
                                        (dir / "full.json").string() + " 2>&1");
  ASSERT_EQ(full.exit_code, 0) << full.output;

  const std::string db = (dir / "killed.db").string();
  const pid_t pid = Spawn({tool, "--dataset", seq, "--db", db, "--sequential",
                           "--max-frames", "300"},
                          (dir / "killed.log").string());
  ASSERT_GT(pid, 0);
  int committed = 0;
  for (int i = 0; i < 2400 && committed < 100; ++i) {  // At most 120 s.
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (!fs::exists(db)) continue;
    try {
      committed = static_cast<int>(Database(db, Database::Mode::kReadOnly).ReadFrames().size());
    } catch (const std::exception&) {
      // Busy with the writer; try again.
    }
  }
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before it was killed";
  ASSERT_GE(committed, 100);
  const int before = static_cast<int>(Database(db, Database::Mode::kReadOnly).ReadFrames().size());
  ASSERT_LT(before, 300);

  const CommandResult resumed =
      RunCommand(tool + " --resume " + db + common + " --log-level info --summary-json " +
                 (dir / "resumed.json").string() + " 2>&1");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  std::cout << "killed after " << before << " frames; resumed:\n" << resumed.output;
  EXPECT_NE(resumed.output.find("relocalization"), std::string::npos) << resumed.output;
  {
    const Database out(db, Database::Mode::kReadOnly);
    EXPECT_EQ(out.IntegrityCheck(), "ok");
    const std::vector<FrameRow> rows = out.ReadFrames();
    ASSERT_EQ(rows.size(), 300u);
    for (size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(rows[i].frame_id, static_cast<frame_t>(i));
    EXPECT_FALSE(out.ReadRun()->finished_at.empty());
    bool has_resume_event = false;
    for (const EventRecord& e : out.ReadEvents()) has_resume_event |= e.type == EventType::kResume;
    EXPECT_TRUE(has_resume_event);
  }
  const std::string full_json = (dir / "full.json").string();
  const std::string resumed_json = (dir / "resumed.json").string();
  const double full_tcr = SummaryValue(full_json, "overall_tcr");
  const double full_ate = SummaryValue(full_json, "ate_rmse_m");
  EXPECT_GE(SummaryValue(resumed_json, "overall_tcr"), 0.95 * full_tcr);
  EXPECT_GE(SummaryValue(resumed_json, "online_tcr"),
            0.95 * SummaryValue(full_json, "online_tcr"));
  EXPECT_LE(SummaryValue(resumed_json, "ate_rmse_m"), 1.05 * full_ate)
      << "uninterrupted ATE " << full_ate;

  // A finished run is not resumed, and --resume takes no --dataset.
  const CommandResult again = RunCommand(tool + " --resume " + db + " 2>&1");
  EXPECT_EQ(again.exit_code, 1) << again.output;
  EXPECT_NE(again.output.find("nothing to resume"), std::string::npos) << again.output;
  const CommandResult mixed = RunCommand(tool + " --resume " + db + " --dataset " + seq + " 2>&1");
  EXPECT_EQ(mixed.exit_code, 2) << mixed.output;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace slamdb
