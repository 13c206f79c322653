// Integration test: a small but realistic slamdb database (three maps, one
// merged into another; tracked, lost, recovered and unrecoverable frames; map
// points; events) written
// through the DatabaseWriter, then queried with the real sqlite3 shell: every
// ```sql block of docs/database.md (the SQL guide), and the views, whose rows must be what the
// test wrote.
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "db/database_writer.h"
#include "db/db_test_util.h"
#include "util/output_path.h"
#include "util/string_util.h"

#include "test_util.h"
#include "test_paths.h"

namespace slamdb {
namespace {

using test::MakeFrameRecord;
using test::MakePose;
using test::TempPath;

// What the test wrote about each frame, after recovery.
struct FrameTruth {
  FrameStatus status;
  FailureReason reason;
  map_t map_id;
  std::string image_path;
  int num_keypoints;
  std::optional<Rigid3d> rough;
  std::optional<Rigid3d> pose;
  double recover_ms = 0;
  bool is_keyframe = false;
  FailureReason lost_reason = FailureReason::kNone;  // The tracker's, kept.
};

struct Scenario {
  std::map<frame_t, FrameTruth> frames;
};

// Map 2 into map 1: keyframe 44 recognized keyframe 30.
const MapMergeRecord kMapMerge = [] {
  MapMergeRecord m;
  m.from_map_id = 2;
  m.into_map_id = 1;
  m.frame_id = 44;
  m.into_keyframe_id = 30;
  m.into_from_from.scale = 0.75;
  m.into_from_from.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()));
  m.into_from_from.translation = Eigen::Vector3d(1, 0, -0.5);
  m.num_inliers = 41;
  return m;
}();

// Frames 0-2: lost before initialization; 3-19 tracked in map 0; 20-27 lost
// (tracking, then relocalization failed); 28-29 lost without parallax; map 1
// initialized at 30, 30-39 tracked; map 2 initialized at 40, 40-44 tracked,
// and keyframe 44 recognizes keyframe 30: map 2 merges into map 1. Recovery
// then registers 20-24 and 28 and gives up on 25.
Scenario WriteScenario(const std::string& path) {
  Scenario scenario;
  Database db(path, Database::Mode::kCreate);
  DatabaseWriterOptions options;
  options.batch_frames = 4;
  DatabaseWriter writer(&db, options, /*threaded=*/true);
  writer.Push([](Database& d) {
    RunInfo run;
    run.program_version = "slamdb 0.1.0";
    run.dataset_path = "/data/vamr_desk";
    run.command_line = "slamdb_run --dataset /data/vamr_desk";
    run.config_yaml = "orb:\n  num_features: 1000\n";
    d.WriteRun(run);
    Camera c;
    c.width = 752;
    c.height = 480;
    c.fx = c.fy = 420;
    c.cx = 376;
    c.cy = 240;
    c.k1 = -0.28;
    d.WriteCamera(c);
    d.WriteMap({0, 3, MapReason::kInit});
    d.WriteMap({1, 30, MapReason::kReinit});
    d.WriteMap({2, 40, MapReason::kReinit});
  });
  for (frame_t i = 0; i < 45; ++i) {
    FrameRecord r;
    if (i < 3) {
      r = MakeFrameRecord(i, FrameStatus::kLost, 30, kInvalidMapId,
                          FailureReason::kNotInitialized);
      r.rough_cam_from_world.reset();
    } else if (i < 20) {
      r = MakeFrameRecord(i, FrameStatus::kTracked, 40, 0);
    } else if (i < 25) {
      r = MakeFrameRecord(i, FrameStatus::kLost, 35, 0, FailureReason::kTrackingFailed);
    } else if (i < 28) {
      r = MakeFrameRecord(i, FrameStatus::kLost, 12, 0, FailureReason::kRelocalizationFailed);
    } else if (i < 30) {
      r = MakeFrameRecord(i, FrameStatus::kLost, 38, kInvalidMapId, FailureReason::kNoParallax);
      r.rough_cam_from_world.reset();
    } else {
      r = MakeFrameRecord(i, FrameStatus::kTracked, 40, i < 40 ? 1 : 2);
    }
    scenario.frames[i] = {r.status,     r.reason,         r.map_id,
                          r.image_path, static_cast<int>(r.keypoints.size()),
                          r.rough_cam_from_world, r.cam_from_world,
                          0,            r.is_keyframe,
                          r.status == FrameStatus::kLost ? r.reason : FailureReason::kNone};
    writer.PushFrame(std::move(r));
    if (i == 3) writer.Push([](Database& d) { d.WriteEvent({EventType::kInit, 3, 0, ""}); });
    if (i == 20) writer.Push([](Database& d) { d.WriteEvent({EventType::kLost, 20, 0, ""}); });
    if (i == 30) writer.Push([](Database& d) { d.WriteEvent({EventType::kReinit, 30, 1, ""}); });
    if (i == 40) writer.Push([](Database& d) { d.WriteEvent({EventType::kReinit, 40, 2, ""}); });
  }
  writer.Push([](Database& d) { d.WriteMapMerge(kMapMerge); });
  writer.Push([](Database& d) {
    d.WriteEvent({EventType::kMerge, 44, 1, "map 2 into map 1 at keyframe 30"});
  });
  for (frame_t i = 40; i < 45; ++i) scenario.frames[i].map_id = 1;
  // Map points: tracking points seen by frames 3-19, recovery points seen by
  // the recovered frames.
  writer.Push([](Database& d) {
    for (point3d_t p = 0; p < 30; ++p) {
      MapPointRecord point;
      point.point_id = p;
      point.map_id = 0;
      point.position = Eigen::Vector3d(0.1 * p, -0.2, 3 + 0.01 * p);
      point.origin = p < 20 ? PointOrigin::kTracking : PointOrigin::kRecovery;
      point.created_frame_id = p < 20 ? 3 : 21;
      d.WriteMapPoint(point);
      std::vector<Observation> observations;
      const frame_t first = p < 20 ? 3 : 20;
      const frame_t last = p < 20 ? 19 : 20 + p % 5;
      for (frame_t f = first; f <= last; ++f) {
        observations.push_back({p, f, static_cast<int32_t>(p % 12)});
      }
      d.WriteObservations(observations);
    }
  });
  // Recovery.
  writer.Push([](Database& d) {
    d.WriteEvent({EventType::kRecoveryStart, 20, 0, "frames 20-29"});
  });
  for (frame_t i : {20, 21, 22, 23, 24, 28}) {
    FrameTruth& t = scenario.frames[i];
    t.status = FrameStatus::kRecovered;
    t.reason = FailureReason::kNone;
    t.map_id = 0;
    t.pose = MakePose(static_cast<double>(i) + 0.1);
    t.recover_ms = 10.0 + static_cast<double>(i);
    t.is_keyframe = i == 22;
    writer.Push([i, t](Database& d) {
      d.UpdateFrameRecovered(i, t.map_id, *t.pose, t.recover_ms, t.is_keyframe);
    });
  }
  scenario.frames[25].status = FrameStatus::kUnrecoverable;
  scenario.frames[25].reason = FailureReason::kPnpFailed;
  writer.Push([](Database& d) { d.UpdateFrameUnrecoverable(25, FailureReason::kPnpFailed, 7.5); });
  writer.Push([](Database& d) {
    d.WriteEvent({EventType::kRecoveryEnd, 29, 0, "6 recovered, 1 unrecoverable"});
  });
  writer.Close();
  return scenario;
}

// Runs the sqlite3 shell on `db_path` with `sql` as its input.
CommandResult RunSqliteShell(const std::string& db_path, const std::string& sql) {
  TempPath script("script");
  {
    std::ofstream out(script.path());
    out << sql << "\n";
  }
  const std::string command = std::string("'") + SLAMDB_SQLITE3_CLI +
                              "' -bail -batch -separator '|' '" + db_path + "' < '" +
                              script.path() + "' 2>&1";
  return RunCommand(command);
}

std::vector<std::vector<std::string>> Rows(const std::string& output) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(output);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    size_t start = 0;
    while (true) {
      const size_t bar = line.find('|', start);
      fields.push_back(line.substr(start, bar - start));
      if (bar == std::string::npos) break;
      start = bar + 1;
    }
    rows.push_back(fields);
  }
  return rows;
}

// The ```sql fenced blocks of a Markdown file.
std::vector<std::string> SqlBlocks(const std::string& markdown) {
  std::vector<std::string> blocks;
  std::istringstream in(markdown);
  std::string line;
  std::optional<std::string> block;
  while (std::getline(in, line)) {
    const std::string trimmed = Trim(line);
    if (!block && trimmed == "```sql") {
      block.emplace();
    } else if (block && trimmed == "```") {
      blocks.push_back(*block);
      block.reset();
    } else if (block) {
      *block += line + "\n";
    }
  }
  return blocks;
}

double ToDouble(const std::string& s) {
  const std::optional<double> v = ParseFiniteDouble(s);
  EXPECT_TRUE(v.has_value()) << "'" << s << "' is not a number";
  return v.value_or(NAN);
}

std::string MapText(map_t map_id) {
  return map_id == kInvalidMapId ? "" : std::to_string(map_id);
}

class SqliteCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(IsRegularFile(SLAMDB_SQLITE3_CLI))
        << "the sqlite3 shell is needed (apt-get install sqlite3): " << SLAMDB_SQLITE3_CLI;
    scenario_ = WriteScenario(db_.path());
  }

  TempPath db_{"cli"};
  Scenario scenario_;
};

TEST_F(SqliteCliTest, DocumentedExamplesRun) {
  const std::string readme_path = std::string(SLAMDB_SOURCE_DIR) + "/docs/database.md";
  ASSERT_TRUE(PathExists(readme_path)) << readme_path;
  const std::vector<std::string> blocks = SqlBlocks(ReadFileToString(readme_path));
  ASSERT_FALSE(blocks.empty()) << readme_path << " has no ```sql blocks to test";
  for (const std::string& sql : blocks) {
    SCOPED_TRACE(sql);
    const CommandResult result = RunSqliteShell(db_.path(), sql);
    EXPECT_EQ(result.exit_code, 0) << result.output;
    EXPECT_THAT(result.output, ::testing::Not(::testing::HasSubstr("Error")));
  }
}

TEST_F(SqliteCliTest, CompletenessView) {
  const CommandResult result = RunSqliteShell(db_.path(), "SELECT * FROM completeness;");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  int64_t tracked = 0, recovered = 0, untracked = 0;
  for (const auto& [id, t] : scenario_.frames) {
    tracked += t.status == FrameStatus::kTracked;
    recovered += t.status == FrameStatus::kRecovered;
    untracked += t.status == FrameStatus::kLost || t.status == FrameStatus::kUnrecoverable;
  }
  const double frames = static_cast<double>(scenario_.frames.size());
  const auto rows = Rows(result.output);
  ASSERT_EQ(rows.size(), 1u) << result.output;
  ASSERT_EQ(rows[0].size(), 6u) << result.output;
  EXPECT_EQ(rows[0][0], std::to_string(scenario_.frames.size()));
  EXPECT_EQ(rows[0][1], std::to_string(tracked));
  EXPECT_EQ(rows[0][2], std::to_string(recovered));
  EXPECT_EQ(rows[0][3], std::to_string(untracked));
  EXPECT_NEAR(ToDouble(rows[0][4]), tracked / frames, 1e-12);
  EXPECT_NEAR(ToDouble(rows[0][5]), (tracked + recovered) / frames, 1e-12);
  // The same numbers through the API.
  Database db(db_.path(), Database::Mode::kReadOnly);
  const Completeness c = db.ReadCompleteness();
  EXPECT_EQ(c.tracked, tracked);
  EXPECT_EQ(c.recovered, recovered);
  EXPECT_NEAR(*c.overall_tcr, (tracked + recovered) / frames, 1e-15);
}

TEST_F(SqliteCliTest, LostFramesView) {
  const CommandResult result = RunSqliteShell(db_.path(), "SELECT * FROM lost_frames;");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  std::vector<std::vector<std::string>> expected;
  for (const auto& [id, t] : scenario_.frames) {
    if (t.status != FrameStatus::kLost && t.status != FrameStatus::kUnrecoverable) continue;
    expected.push_back({std::to_string(id), t.image_path, ToString(t.status),
                        ToString(t.reason), ToString(t.lost_reason), MapText(t.map_id),
                        std::to_string(t.num_keypoints)});
  }
  const auto rows = Rows(result.output);
  ASSERT_EQ(rows.size(), expected.size()) << result.output;
  for (size_t i = 0; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), 10u) << result.output;
    // frame_id, timestamp, image_path, status, reason, lost_reason, map_id,
    // num_keypoints, ...
    const std::vector<std::string> got = {rows[i][0], rows[i][2], rows[i][3], rows[i][4],
                                          rows[i][5], rows[i][6], rows[i][7]};
    EXPECT_EQ(got, expected[i]);
  }
}

TEST_F(SqliteCliTest, RecoveredFramesView) {
  const CommandResult result = RunSqliteShell(db_.path(), "SELECT * FROM recovered_frames;");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const auto rows = Rows(result.output);
  size_t i = 0;
  for (const auto& [id, t] : scenario_.frames) {
    if (t.status != FrameStatus::kRecovered) continue;
    ASSERT_LT(i, rows.size()) << result.output;
    const auto& row = rows[i++];
    ASSERT_EQ(row.size(), 9u) << result.output;
    // frame_id, timestamp, image_path, lost_reason, map_id, recover_ms,
    // is_keyframe, num_matched_points, rough_translation_change.
    EXPECT_EQ(row[0], std::to_string(id));
    EXPECT_EQ(row[2], t.image_path);
    EXPECT_EQ(row[3], ToString(t.lost_reason));
    EXPECT_EQ(row[4], MapText(t.map_id));
    EXPECT_NEAR(ToDouble(row[5]), t.recover_ms, 1e-9);
    EXPECT_EQ(row[6], t.is_keyframe ? "1" : "0");
    if (t.rough) {
      const double change = (t.rough->translation - t.pose->translation).norm();
      EXPECT_NEAR(ToDouble(row[8]), change, 1e-9);
    } else {
      EXPECT_EQ(row[8], "");  // NULL without a rough pose.
    }
  }
  EXPECT_EQ(i, rows.size()) << result.output;
  EXPECT_EQ(i, 6u);
}

TEST_F(SqliteCliTest, FrameStatusCountsView) {
  const CommandResult result = RunSqliteShell(db_.path(), "SELECT * FROM frame_status_counts;");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  // ORDER BY map_id, status: NULL map first, then codes alphabetically.
  std::map<std::pair<map_t, std::string>, int> counts;
  for (const auto& [id, t] : scenario_.frames) ++counts[{t.map_id, ToString(t.status)}];
  std::vector<std::vector<std::string>> expected;
  for (const auto& [key, n] : counts) {
    expected.push_back({MapText(key.first), key.second, std::to_string(n)});
  }
  EXPECT_EQ(Rows(result.output), expected) << result.output;
}

TEST_F(SqliteCliTest, MapsAtEndView) {
  const CommandResult result = RunSqliteShell(db_.path(), "SELECT * FROM maps_at_end;");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  // map_id, created_frame_id, reason, frames, posed_frames, keyframes; map 2
  // is gone (merged), its frames are map 1's.
  std::map<map_t, std::vector<int>> counts;
  for (const auto& [id, t] : scenario_.frames) {
    if (t.map_id == kInvalidMapId) continue;
    std::vector<int>& c = counts[t.map_id];
    c.resize(3);
    ++c[0];
    c[1] += t.pose.has_value();
    c[2] += t.is_keyframe;
  }
  ASSERT_EQ(counts.size(), 2u);
  const std::vector<std::vector<std::string>> expected = {
      {"0", "3", "init", std::to_string(counts[0][0]), std::to_string(counts[0][1]),
       std::to_string(counts[0][2])},
      {"1", "30", "reinit", std::to_string(counts[1][0]), std::to_string(counts[1][1]),
       std::to_string(counts[1][2])}};
  EXPECT_EQ(Rows(result.output), expected) << result.output;
  const CommandResult merges = RunSqliteShell(
      db_.path(), "SELECT from_map_id, into_map_id, frame_id, into_keyframe_id, scale, "
                  "num_inliers FROM map_merges;");
  ASSERT_EQ(merges.exit_code, 0) << merges.output;
  EXPECT_EQ(Rows(merges.output),
            (std::vector<std::vector<std::string>>{{"2", "1", "44", "30", "0.75", "41"}}));
}

}  // namespace
}  // namespace slamdb
