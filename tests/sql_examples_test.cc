// The SQL guide's queries (schema/examples.sql) on a real run, through the
// real sqlite3 shell: each runs, and its figures agree with what slamdb's
// Database reads from the same file.
#include <unistd.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "db/database.h"
#include "test_util.h"
#include "test_paths.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;

// The "-- name:" sections of examples.sql, by name.
std::map<std::string, std::string> ReadExamples(const std::string& path) {
  std::ifstream in(path);
  std::map<std::string, std::string> queries;
  std::string line, name;
  while (std::getline(in, line)) {
    const std::string marker = "-- name: ";
    if (line.rfind(marker, 0) == 0) {
      name = line.substr(marker.size());
      queries[name];
    } else if (!name.empty()) {
      queries[name] += line + "\n";
    }
  }
  return queries;
}

std::vector<std::vector<std::string>> Rows(const std::string& output) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(output);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> row;
    std::string cell;
    std::istringstream cells(line);
    while (std::getline(cells, cell, '|')) row.push_back(cell);
    if (!line.empty() && line.back() == '|') row.push_back("");
    rows.push_back(row);
  }
  return rows;
}

long Sum(const std::vector<std::vector<std::string>>& rows, size_t column) {
  long total = 0;
  for (const auto& row : rows) total += std::stol(row.at(column));
  return total;
}

class SqlExamplesTest : public ::testing::Test {
 protected:
  // One run for all queries: the shipped sample with 30 frames of pure
  // rotation first (lost, then recovered) and recovery keyframes on (so
  // recovery creates points).
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("slamdb_sql_examples_" + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    const std::string tools = SLAMDB_TOOLS_DIR;
    const CommandResult perturb = RunCommand(
        tools + "/slamdb_perturb --in " + std::string(SLAMDB_SOURCE_DIR) +
        "/data/synth_room --out " + Path("rot") + " --spec rotation:0:30:10 2>&1");
    ASSERT_EQ(perturb.exit_code, 0) << perturb.output;
    std::ofstream(Path("kf.yaml")) << "recovery:\n  insert_keyframes: true\n";
    const CommandResult run =
        RunCommand(tools + "/slamdb_run --dataset " + Path("rot") + " --db " + Path("run.db") +
                   " --sequential --config " + Path("kf.yaml") + " 2>&1");
    ASSERT_EQ(run.exit_code, 0) << run.output;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  static std::string Path(const std::string& name) { return (*dir_ / name).string(); }

  void SetUp() override {
    ASSERT_TRUE(fs::exists(Path("run.db")));
    queries_ = ReadExamples(std::string(SLAMDB_SOURCE_DIR) + "/schema/examples.sql");
  }

  // The rows of one named query (no header, '|'-separated).
  std::vector<std::vector<std::string>> Query(const std::string& name) {
    EXPECT_EQ(queries_.count(name), 1u) << name;
    const std::string script = Path(name + ".sql");
    std::ofstream(script) << queries_[name];
    const CommandResult r = RunCommand(std::string("'") + SLAMDB_SQLITE3_CLI +
                                       "' -bail -batch -separator '|' '" + Path("run.db") +
                                       "' < '" + script + "' 2>&1");
    EXPECT_EQ(r.exit_code, 0) << name << "\n" << r.output;
    return Rows(r.output);
  }

  static fs::path* dir_;
  std::map<std::string, std::string> queries_;
};

fs::path* SqlExamplesTest::dir_ = nullptr;

TEST_F(SqlExamplesTest, TheWholeFileRunsInTheShell) {
  const CommandResult r = RunCommand(std::string("'") + SLAMDB_SQLITE3_CLI + "' -bail '" +
                                     Path("run.db") + "' < '" + SLAMDB_SOURCE_DIR +
                                     "/schema/examples.sql' 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("Error"), std::string::npos) << r.output;
  EXPECT_EQ(queries_.size(), 8u);
}

TEST_F(SqlExamplesTest, LossStretchesAndReasons) {
  const Database db(Path("run.db"), Database::Mode::kReadOnly);
  int untracked_ever = 0, recovered = 0;
  for (const FrameRow& row : db.ReadFrames()) {
    untracked_ever += row.lost_reason != FailureReason::kNone;
    recovered += row.status == FrameStatus::kRecovered;
  }
  ASSERT_GT(recovered, 20);
  frame_t init_frame = kInvalidFrameId;
  for (const EventRecord& e : db.ReadEvents()) {
    if (e.type == EventType::kInit && init_frame == kInvalidFrameId) init_frame = e.frame_id;
  }

  // first_frame | last_frame | frames | recovered | lost_reasons | ended_by
  const auto stretches = Query("loss_stretches");
  ASSERT_FALSE(stretches.empty());
  EXPECT_EQ(Sum(stretches, 2), untracked_ever);
  EXPECT_EQ(Sum(stretches, 3), recovered);
  for (const auto& s : stretches) {
    EXPECT_EQ(std::stol(s[1]) - std::stol(s[0]) + 1, std::stol(s[2])) << "consecutive";
  }
  // The rotation at the start is one stretch, ended by the initialization.
  EXPECT_EQ(stretches[0][5], "init at frame " + std::to_string(init_frame));
  EXPECT_EQ(std::stol(stretches[0][1]), init_frame - 1);

  // lost_reason | frames | recovered | unrecoverable | still_lost
  const auto reasons = Query("lost_frames_by_reason");
  EXPECT_EQ(Sum(reasons, 1), untracked_ever);
  EXPECT_EQ(Sum(reasons, 2), recovered);
  for (const auto& r : reasons) {
    EXPECT_TRUE(FailureReasonFromString(r[0]).has_value()) << r[0];
  }
}

TEST_F(SqlExamplesTest, RecoveredFramesAndTheirPoints) {
  const Database db(Path("run.db"), Database::Mode::kReadOnly);
  std::map<frame_t, FrameRow> recovered;
  for (const FrameRow& row : db.ReadFrames()) {
    if (row.status == FrameStatus::kRecovered) recovered[row.frame_id] = row;
  }
  // frame_id | lost_reason | recover_ms | is_keyframe | num_matched_points | rough_change
  const auto rows = Query("recovered_frames");
  ASSERT_EQ(rows.size(), recovered.size());
  for (const auto& r : rows) {
    const FrameRow& row = recovered.at(std::stol(r[0]));
    EXPECT_EQ(r[1], ToString(row.lost_reason));
    EXPECT_NEAR(std::stod(r[2]), *row.recover_ms, 1e-3);
    EXPECT_GE(std::stoi(r[4]), 30) << "registered on at least 30 map points";
    EXPECT_EQ(std::stoi(r[4]), db.ReadFrameRecord(row.frame_id)->point_matches.size());
  }

  int recovery_points = 0;
  for (const MapPointRecord& p : db.ReadMapPoints()) {
    recovery_points += p.origin == PointOrigin::kRecovery;
  }
  ASSERT_GT(recovery_points, 0);
  // point_id | map_id | created_frame_id | culled | keyframes_observing | later
  const auto points = Query("recovery_points");
  EXPECT_EQ(static_cast<int>(points.size()), recovery_points);
  std::map<point3d_t, int> observing;
  for (const Observation& o : db.ReadObservations()) ++observing[o.point_id];
  for (const auto& p : points) {
    EXPECT_EQ(std::stoi(p[4]), observing[std::stol(p[0])]) << p[0];
    EXPECT_LE(std::stoi(p[5]), std::stoi(p[4]));
  }
}

TEST_F(SqlExamplesTest, MapCompletenessAndRecoveryRuns) {
  const Database db(Path("run.db"), Database::Mode::kReadOnly);
  const Completeness c = db.ReadCompleteness();
  // map_id | frames | tracked | recovered | untracked | share
  const auto maps = Query("map_completeness");
  EXPECT_EQ(Sum(maps, 1), c.frames);
  EXPECT_EQ(Sum(maps, 2), c.tracked);
  EXPECT_EQ(Sum(maps, 3), c.recovered);
  EXPECT_EQ(Sum(maps, 4), c.untracked);
  double share = 0;
  for (const auto& m : maps) share += std::stod(m[5]);
  EXPECT_NEAR(share, 1.0, 1e-3);

  int starts = 0;
  for (const EventRecord& e : db.ReadEvents()) starts += e.type == EventType::kRecoveryStart;
  ASSERT_GT(starts, 0);
  // trigger_frame | started | finished
  const auto runs = Query("recovery_runs");
  EXPECT_EQ(static_cast<int>(runs.size()), starts);
  for (const auto& r : runs) {
    ASSERT_EQ(r.size(), 3u);
    EXPECT_NE(r[2].find("recovered"), std::string::npos) << r[2];
  }
}

TEST_F(SqlExamplesTest, MapMergesAndMapsAtEnd) {
  const Database db(Path("run.db"), Database::Mode::kReadOnly);
  const std::vector<MapMergeRecord> merges = db.ReadMapMerges();
  // from_map_id | from_created_at | into_map_id | frame_id | into_keyframe_id | scale | inliers
  const auto rows = Query("map_merges");
  ASSERT_EQ(rows.size(), merges.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(std::stol(rows[i][0]), merges[i].from_map_id);
    EXPECT_EQ(std::stol(rows[i][2]), merges[i].into_map_id);
    EXPECT_EQ(std::stol(rows[i][3]), merges[i].frame_id);
    EXPECT_EQ(std::stoi(rows[i][6]), merges[i].num_inliers);
  }

  // map_id | created_frame_id | reason | frames | posed_frames | keyframes | posed_share
  const auto maps = Query("maps_at_end");
  const std::vector<MapAtEnd> at_end = db.ReadMapsAtEnd();
  ASSERT_EQ(maps.size(), at_end.size());
  ASSERT_FALSE(maps.empty());
  // Every frame with a map is in one the run ends with (merged maps hold none).
  long in_a_map = 0, posed = 0;
  for (const FrameRow& row : db.ReadFrames()) {
    in_a_map += row.map_id != kInvalidMapId;
    posed += row.cam_from_world.has_value();
  }
  EXPECT_EQ(Sum(maps, 3), in_a_map);
  EXPECT_EQ(Sum(maps, 4), posed);
  double share = 0;
  for (size_t i = 0; i < maps.size(); ++i) {
    EXPECT_EQ(std::stol(maps[i][0]), at_end[i].map_id);
    share += std::stod(maps[i][6]);
  }
  EXPECT_NEAR(share, 1.0, 1e-3);
}

}  // namespace
}  // namespace slamdb
