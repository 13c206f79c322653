#include "db/database.h"

#include <cstring>
#include <fstream>
#include <map>
#include <regex>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "db/db_test_util.h"
#include "util/check.h"
#include "util/output_path.h"
#include "test_paths.h"

namespace slamdb {
namespace {

using ::testing::HasSubstr;
using test::MakeFrameRecord;
using test::MakePose;
using test::TempPath;

// Expects `f` to throw exception type E whose message contains every part.
template <typename E, typename F>
void ExpectError(F f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "nothing thrown";
  } catch (const E& e) {
    for (const std::string& part : parts) EXPECT_THAT(e.what(), HasSubstr(part));
  }
}

// Runs one SQL statement on a raw connection and returns the first column of
// the first row as text ("NULL" for NULL, "" without rows).
std::string QueryText(sqlite3* db, const std::string& sql) {
  sqlite3_stmt* s = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr), SQLITE_OK) << sql;
  std::string result;
  if (sqlite3_step(s) == SQLITE_ROW) {
    const unsigned char* text = sqlite3_column_text(s, 0);
    result = text ? reinterpret_cast<const char*>(text) : "NULL";
  }
  sqlite3_finalize(s);
  return result;
}

void ExpectSamePose(const std::optional<Rigid3d>& a, const std::optional<Rigid3d>& b) {
  ASSERT_EQ(a.has_value(), b.has_value());
  if (!a) return;
  EXPECT_EQ(a->rotation.coeffs(), b->rotation.coeffs());
  EXPECT_EQ(a->translation, b->translation);
}

void ExpectSameRecord(const FrameRecord& a, const FrameRecord& b) {
  EXPECT_EQ(a.frame_id, b.frame_id);
  EXPECT_EQ(a.camera_id, b.camera_id);
  EXPECT_EQ(a.timestamp, b.timestamp);
  EXPECT_EQ(a.image_path, b.image_path);
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.reason, b.reason);
  EXPECT_EQ(a.map_id, b.map_id);
  ExpectSamePose(a.rough_cam_from_world, b.rough_cam_from_world);
  ExpectSamePose(a.cam_from_world, b.cam_from_world);
  EXPECT_EQ(a.num_matched_points, b.num_matched_points);
  EXPECT_EQ(a.track_ms, b.track_ms);
  EXPECT_EQ(a.extract_ms, b.extract_ms);
  EXPECT_EQ(a.is_keyframe, b.is_keyframe);
  EXPECT_EQ(a.reference_keyframe_id, b.reference_keyframe_id);
  ASSERT_EQ(a.keypoints.size(), b.keypoints.size());
  for (size_t i = 0; i < a.keypoints.size(); ++i) {
    EXPECT_EQ(a.keypoints[i].u, b.keypoints[i].u);
    EXPECT_EQ(a.keypoints[i].v, b.keypoints[i].v);
    EXPECT_EQ(a.keypoints[i].raw_u, b.keypoints[i].raw_u);
    EXPECT_EQ(a.keypoints[i].raw_v, b.keypoints[i].raw_v);
    EXPECT_EQ(a.keypoints[i].angle_deg, b.keypoints[i].angle_deg);
    EXPECT_EQ(a.keypoints[i].octave, b.keypoints[i].octave);
  }
  EXPECT_EQ(a.descriptors, b.descriptors);
  ASSERT_EQ(a.frame_matches.size(), b.frame_matches.size());
  for (size_t i = 0; i < a.frame_matches.size(); ++i) {
    EXPECT_EQ(a.frame_matches[i].other_frame_id, b.frame_matches[i].other_frame_id);
    EXPECT_EQ(a.frame_matches[i].kind, b.frame_matches[i].kind);
    EXPECT_EQ(a.frame_matches[i].pairs, b.frame_matches[i].pairs);
  }
  ASSERT_EQ(a.point_matches.size(), b.point_matches.size());
  for (size_t i = 0; i < a.point_matches.size(); ++i) {
    EXPECT_EQ(a.point_matches[i].keypoint_idx, b.point_matches[i].keypoint_idx);
    EXPECT_EQ(a.point_matches[i].point_id, b.point_matches[i].point_id);
  }
}

Camera MakeCamera(bool distorted) {
  Camera c;
  c.width = 752;
  c.height = 480;
  c.fx = 458.654;
  c.fy = 457.296;
  c.cx = 367.215;
  c.cy = 248.375;
  if (distorted) {
    c.k1 = -0.28340811;
    c.k2 = 0.07395907;
    c.p1 = 0.00019359;
    c.p2 = 1.76187114e-05;
  }
  return c;
}

// A database with a run, a camera and maps 0 and 1: what frames refer to.
void WriteParents(Database* db) {
  RunInfo run;
  run.program_version = "slamdb 0.1.0";
  run.started_at = "2024-05-01T12:00:00Z";
  run.config_yaml = "tracking: {}\n";
  db->WriteRun(run);
  db->WriteCamera(MakeCamera(true));
  db->WriteMap({0, 0, MapReason::kInit});
  db->WriteMap({1, 20, MapReason::kReinit});
}

TEST(Database, SchemaIsTheShippedFile) {
  EXPECT_EQ(std::string(SchemaSql()),
            ReadFileToString(std::string(SLAMDB_SOURCE_DIR) + "/schema/slamdb.sql"));
}

TEST(Database, CreateInMemory) {
  Database db(":memory:", Database::Mode::kCreate);
  EXPECT_EQ(QueryText(db.handle(), "PRAGMA user_version"), std::to_string(Database::kSchemaVersion));
  EXPECT_EQ(QueryText(db.handle(), "PRAGMA foreign_keys"), "1");
  EXPECT_EQ(db.IntegrityCheck(), "ok");
  const Completeness c = db.ReadCompleteness();
  EXPECT_EQ(c.frames, 0);
  EXPECT_EQ(c.tracked, 0);
  EXPECT_FALSE(c.online_tcr.has_value());
  EXPECT_FALSE(c.overall_tcr.has_value());
  EXPECT_TRUE(db.ReadFrames().empty());
  EXPECT_FALSE(db.ReadRun().has_value());
}

TEST(Database, RunCameraMapRoundTrip) {
  Database db(":memory:", Database::Mode::kCreate);
  RunInfo run;
  run.program_version = "slamdb 0.1.0";
  run.dataset_path = "/data/seq";
  run.command_line = "slamdb_run --dataset /data/seq";
  run.config_yaml = "orb:\n  num_features: 1500\n";
  db.WriteRun(run);
  const std::optional<RunInfo> read = db.ReadRun();
  ASSERT_TRUE(read.has_value());
  EXPECT_EQ(read->program_version, run.program_version);
  EXPECT_EQ(read->dataset_path, run.dataset_path);
  EXPECT_EQ(read->command_line, run.command_line);
  EXPECT_EQ(read->config_yaml, run.config_yaml);
  EXPECT_TRUE(std::regex_match(read->started_at,
                               std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ)")))
      << read->started_at;
  EXPECT_FALSE(db.ReadRun(2).has_value());

  EXPECT_EQ(db.WriteCamera(MakeCamera(true)), 1);
  EXPECT_EQ(db.WriteCamera(MakeCamera(false)), 2);
  const auto cameras = db.ReadCameras();
  ASSERT_EQ(cameras.size(), 2u);
  EXPECT_EQ(cameras[0].first, 1);
  EXPECT_EQ(cameras[0].second.k1, MakeCamera(true).k1);
  EXPECT_EQ(cameras[0].second.p2, MakeCamera(true).p2);
  EXPECT_EQ(cameras[1].second.fx, MakeCamera(false).fx);
  EXPECT_EQ(cameras[1].second.width, 752);
  EXPECT_EQ(QueryText(db.handle(), "SELECT model FROM cameras WHERE camera_id = 1"), "OPENCV");
  EXPECT_EQ(QueryText(db.handle(), "SELECT model FROM cameras WHERE camera_id = 2"), "PINHOLE");

  db.WriteMap({0, 0, MapReason::kInit});
  db.WriteMap({1, 57, MapReason::kReinit});
  const auto maps = db.ReadMaps();
  ASSERT_EQ(maps.size(), 2u);
  EXPECT_EQ(maps[1].map_id, 1);
  EXPECT_EQ(maps[1].created_frame_id, 57);
  EXPECT_EQ(maps[1].reason, MapReason::kReinit);
}

TEST(Database, FrameRecordsRoundTripWithBlobsAndNullPoses) {
  Database db(":memory:", Database::Mode::kCreate);
  WriteParents(&db);
  std::vector<FrameRecord> frames = {
      MakeFrameRecord(0, FrameStatus::kTracked, 60),
      MakeFrameRecord(1, FrameStatus::kLost, 30, 0, FailureReason::kTooFewMatches),
      MakeFrameRecord(2, FrameStatus::kLost, 0, kInvalidMapId,
                      FailureReason::kUnreadableImage),
      MakeFrameRecord(3, FrameStatus::kTracked, 25, 1),
  };
  frames[2].rough_cam_from_world.reset();  // No prediction at all.
  // Read back ordered by (other_frame_id, kind): the keyframe match first.
  frames[3].frame_matches.insert(frames[3].frame_matches.begin(),
                                 FrameMatches{0, "keyframe", {{0, 5}, {3, 1}}});
  for (const FrameRecord& f : frames) db.WriteFrame(f);

  for (const FrameRecord& f : frames) {
    SCOPED_TRACE(f.frame_id);
    const std::optional<FrameRecord> read = db.ReadFrameRecord(f.frame_id);
    ASSERT_TRUE(read.has_value());
    ExpectSameRecord(*read, f);
  }
  EXPECT_FALSE(db.ReadFrameRecord(99).has_value());

  // The raw columns: NULL poses and reasons, empty (not NULL) blobs.
  sqlite3* h = db.handle();
  EXPECT_EQ(QueryText(h, "SELECT reason FROM frames WHERE frame_id = 0"), "NULL");
  EXPECT_EQ(QueryText(h, "SELECT reason FROM frames WHERE frame_id = 1"), "too_few_matches");
  EXPECT_EQ(QueryText(h, "SELECT qw IS NULL AND rough_qw IS NOT NULL FROM frames "
                         "WHERE frame_id = 1"), "1");
  EXPECT_EQ(QueryText(h, "SELECT rough_tz IS NULL AND tz IS NULL FROM frames "
                         "WHERE frame_id = 2"), "1");
  EXPECT_EQ(QueryText(h, "SELECT map_id FROM frames WHERE frame_id = 2"), "NULL");
  EXPECT_EQ(QueryText(h, "SELECT typeof(keypoints) || length(keypoints) FROM "
                         "frame_features WHERE frame_id = 2"), "blob0");
  EXPECT_EQ(QueryText(h, "SELECT length(keypoints) || ' ' || length(descriptors) FROM "
                         "frame_features WHERE frame_id = 0"), "1440 1920");
  EXPECT_EQ(QueryText(h, "SELECT count(*) FROM frame_matches WHERE frame_id = 3"), "2");

  const std::vector<FrameRow> rows = db.ReadFrames();
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0].num_keypoints, 60);
  EXPECT_EQ(rows[1].reason, FailureReason::kTooFewMatches);
  EXPECT_EQ(rows[0].track_ms, frames[0].track_ms);
  EXPECT_FALSE(rows[0].recover_ms.has_value());
  EXPECT_EQ(rows[2].map_id, kInvalidMapId);
  const std::optional<FrameRow> row = db.ReadFrameRow(3);
  ASSERT_TRUE(row.has_value());
  EXPECT_EQ(row->map_id, 1);
  ExpectSamePose(row->cam_from_world, frames[3].cam_from_world);

  const auto lost = db.ReadFramesWithStatus({FrameStatus::kLost});
  ASSERT_EQ(lost.size(), 2u);
  EXPECT_EQ(lost[0].frame_id, 1);
  EXPECT_EQ(lost[1].frame_id, 2);
  EXPECT_EQ(db.ReadFramesWithStatus({FrameStatus::kTracked, FrameStatus::kLost}).size(), 4u);
  EXPECT_TRUE(db.ReadFramesWithStatus({}).empty());
}

TEST(Database, ReasonIsNullForPosedFramesWhateverTheRecordSays) {
  Database db(":memory:", Database::Mode::kCreate);
  WriteParents(&db);
  FrameRecord f = MakeFrameRecord(0, FrameStatus::kTracked);
  f.reason = FailureReason::kNotInitialized;  // FrameRecord's default.
  db.WriteFrame(f);
  EXPECT_EQ(db.ReadFrameRow(0)->reason, FailureReason::kNone);
}

TEST(Database, UpdatesOfTheLedger) {
  Database db(":memory:", Database::Mode::kCreate);
  WriteParents(&db);
  for (frame_t i = 0; i < 4; ++i) {
    db.WriteFrame(MakeFrameRecord(i, i < 2 ? FrameStatus::kTracked : FrameStatus::kLost));
  }
  const Rigid3d recovered_pose = MakePose(7.5);
  db.UpdateFrameRecovered(2, 1, recovered_pose, 42.5, true);
  db.UpdateFrameUnrecoverable(3, FailureReason::kPnpFailed, 3.25);
  const Rigid3d refined = MakePose(-1.0);
  db.UpdateFramePose(0, refined);
  db.UpdateKeyframeFlag(1, true);

  EXPECT_EQ(db.ReadFrameRow(0)->lost_reason, FailureReason::kNone);
  const std::optional<FrameRow> r2 = db.ReadFrameRow(2);
  EXPECT_EQ(r2->status, FrameStatus::kRecovered);
  EXPECT_EQ(r2->reason, FailureReason::kNone);
  EXPECT_EQ(r2->lost_reason, FailureReason::kTrackingFailed);  // The tracker's, kept.
  EXPECT_EQ(r2->map_id, 1);
  EXPECT_EQ(r2->recover_ms, 42.5);
  EXPECT_TRUE(r2->is_keyframe);
  ExpectSamePose(r2->cam_from_world, recovered_pose);
  const std::optional<FrameRow> r3 = db.ReadFrameRow(3);
  EXPECT_EQ(r3->status, FrameStatus::kUnrecoverable);
  EXPECT_EQ(r3->reason, FailureReason::kPnpFailed);
  EXPECT_EQ(r3->lost_reason, FailureReason::kTrackingFailed);
  EXPECT_EQ(r3->recover_ms, 3.25);
  EXPECT_FALSE(r3->cam_from_world.has_value());
  ExpectSamePose(db.ReadFrameRow(0)->cam_from_world, refined);
  EXPECT_TRUE(db.ReadFrameRow(1)->is_keyframe);

  // Preconditions: only untracked frames are recovered, only posed ones refined.
  EXPECT_THROW(db.UpdateFrameRecovered(0, 0, recovered_pose, 1, false), CheckError);
  EXPECT_THROW(db.UpdateFramePose(3, refined), CheckError);
  EXPECT_THROW(db.UpdateKeyframeFlag(99, true), CheckError);
  // The initializer's reference frame, written lost, becomes tracked.
  db.WriteFrame(MakeFrameRecord(4, FrameStatus::kLost));
  db.UpdateFrameTracked(4, 1, refined, true);
  const std::optional<FrameRow> r4 = db.ReadFrameRow(4);
  EXPECT_EQ(r4->status, FrameStatus::kTracked);
  EXPECT_EQ(r4->reason, FailureReason::kNone);
  EXPECT_EQ(r4->lost_reason, FailureReason::kNone);  // Tracked after all.
  EXPECT_EQ(r4->map_id, 1);
  EXPECT_TRUE(r4->is_keyframe);
  ExpectSamePose(r4->cam_from_world, refined);
  EXPECT_THROW(db.UpdateFrameTracked(4, 1, refined, true), CheckError);
  // Recovering an unrecoverable frame later (relaxed thresholds) is allowed.
  db.UpdateFrameRecovered(3, 0, recovered_pose, 9, false);
  EXPECT_EQ(db.ReadFrameRow(3)->status, FrameStatus::kRecovered);
  EXPECT_EQ(db.ReadFrameRow(3)->lost_reason, FailureReason::kTrackingFailed);
}

// 70 rows: two statements of 32 rows and 6 of one, the same rows as 70
// single writes, a later row of a key replacing an earlier one.
TEST(Database, ManyPointsAndObservationsAreWrittenSeveralRowsAStatement) {
  Database db(":memory:", Database::Mode::kCreate);
  WriteParents(&db);
  db.WriteFrame(MakeFrameRecord(0, FrameStatus::kTracked));
  db.WriteFrame(MakeFrameRecord(1, FrameStatus::kTracked));
  std::vector<MapPointRecord> points;
  std::vector<Observation> observations;
  for (int i = 0; i < 70; ++i) {
    MapPointRecord p;
    p.point_id = 100 + i;
    p.map_id = i % 2;
    p.position = Eigen::Vector3d(i, -0.5 * i, 2);
    p.origin = i % 3 ? PointOrigin::kTracking : PointOrigin::kRecovery;
    p.created_frame_id = i % 2;
    p.descriptor[i % kDescriptorBytes] = static_cast<uint8_t>(i);
    p.culled = i % 5 == 0;
    points.push_back(p);
    observations.push_back({100 + i, i % 2, i});
  }
  points[40] = points[3];  // Point 103 again, moved.
  points[40].position.x() = 42;
  observations[40] = {103, 0, 99};
  db.WriteMapPoints(points);
  db.WriteObservations(observations);

  std::map<point3d_t, MapPointRecord> expected_points;
  for (const MapPointRecord& p : points) expected_points[p.point_id] = p;
  const std::vector<MapPointRecord> read = db.ReadMapPoints();
  ASSERT_EQ(read.size(), expected_points.size());
  for (const MapPointRecord& p : read) {
    const MapPointRecord& e = expected_points.at(p.point_id);
    EXPECT_EQ(p.map_id, e.map_id);
    EXPECT_EQ(p.position, e.position);
    EXPECT_EQ(p.origin, e.origin);
    EXPECT_EQ(p.created_frame_id, e.created_frame_id);
    EXPECT_EQ(p.descriptor, e.descriptor);
    EXPECT_EQ(p.culled, e.culled);
  }
  EXPECT_EQ(expected_points.at(103).position.x(), 42);
  std::map<std::pair<point3d_t, frame_t>, int32_t> expected_observations;
  for (const Observation& o : observations) {
    expected_observations[{o.point_id, o.frame_id}] = o.keypoint_idx;
  }
  const std::vector<Observation> read_observations = db.ReadObservations();
  ASSERT_EQ(read_observations.size(), expected_observations.size());
  for (const Observation& o : read_observations) {
    EXPECT_EQ(o.keypoint_idx, expected_observations.at({o.point_id, o.frame_id}));
  }
  EXPECT_EQ(expected_observations.at({103, 0}), 99);
  int64_t executions = 0;
  int64_t statements = 0;
  for (const StatementProfile& p : db.StatementProfiles()) {
    if (p.sql.rfind("INSERT OR REPLACE INTO observations", 0) == 0) {
      executions += p.executions;
      ++statements;
    }
  }
  EXPECT_EQ(statements, 2);
  EXPECT_EQ(executions, 2 + 6);
}

TEST(Database, MapPointsObservationsEvents) {
  Database db(":memory:", Database::Mode::kCreate);
  WriteParents(&db);
  db.WriteFrame(MakeFrameRecord(0, FrameStatus::kTracked));
  db.WriteFrame(MakeFrameRecord(1, FrameStatus::kTracked, 40, 1));

  MapPointRecord p;
  p.point_id = 10;
  p.map_id = 0;
  p.position = Eigen::Vector3d(1.25, -2.5, 7.0);
  p.origin = PointOrigin::kRecovery;
  p.created_frame_id = 0;
  for (int i = 0; i < kDescriptorBytes; ++i) p.descriptor[i] = static_cast<uint8_t>(255 - i);
  db.WriteMapPoint(p);
  MapPointRecord q = p;
  q.point_id = 11;
  q.map_id = 1;
  q.origin = PointOrigin::kTracking;
  db.WriteMapPoint(q);
  db.WriteObservations({{10, 0, 5}, {10, 1, 7}, {11, 1, 2}});
  // Bundle adjustment moves point 10 and culls it: the row is updated in place.
  p.position = Eigen::Vector3d(1.0, -2.0, 6.5);
  p.culled = true;
  db.WriteMapPoint(p);

  const auto points = db.ReadMapPoints();
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[0].position, p.position);
  EXPECT_TRUE(points[0].culled);
  EXPECT_EQ(points[0].origin, PointOrigin::kRecovery);
  EXPECT_EQ(points[0].descriptor, p.descriptor);
  EXPECT_EQ(points[1].origin, PointOrigin::kTracking);
  const auto map1 = db.ReadMapPoints(1);
  ASSERT_EQ(map1.size(), 1u);
  EXPECT_EQ(map1[0].point_id, 11);
  EXPECT_FALSE(map1[0].culled);
  db.MarkPointCulled(11);
  EXPECT_TRUE(db.ReadMapPoints(1)[0].culled);
  EXPECT_THROW(db.MarkPointCulled(99), CheckError);

  EXPECT_EQ(db.ReadObservations().size(), 3u);
  db.DeleteObservation(10, 1);
  const auto of_frame1 = db.ReadObservationsOfFrame(1);
  ASSERT_EQ(of_frame1.size(), 1u);
  EXPECT_EQ(of_frame1[0].point_id, 11);
  EXPECT_EQ(of_frame1[0].keypoint_idx, 2);
  // An observation of a point that does not exist violates a foreign key.
  EXPECT_THROW(db.WriteObservations({{999, 0, 1}}), CheckError);

  db.WriteEvent({EventType::kInit, 0, 0, ""});
  db.WriteEvent({EventType::kRecoveryStart, kInvalidFrameId, kInvalidMapId, "frames 2-3"});
  const auto events = db.ReadEvents();
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].type, EventType::kInit);
  EXPECT_EQ(events[0].frame_id, 0);
  EXPECT_EQ(events[0].detail, "");
  EXPECT_EQ(events[1].type, EventType::kRecoveryStart);
  EXPECT_EQ(events[1].frame_id, kInvalidFrameId);
  EXPECT_EQ(events[1].map_id, kInvalidMapId);
  EXPECT_EQ(events[1].detail, "frames 2-3");
  EXPECT_EQ(QueryText(db.handle(), "SELECT frame_id FROM events WHERE event_id = 2"), "NULL");
}

TEST(Database, WritingConnectionsUseWalWithLessFrequentCheckpoints) {
  TempPath tmp("pragmas");
  {
    Database db(tmp.path(), Database::Mode::kCreate);
    EXPECT_EQ(QueryText(db.handle(), "PRAGMA journal_mode"), "wal");
    EXPECT_EQ(QueryText(db.handle(), "PRAGMA wal_autocheckpoint"), "10000");
    EXPECT_EQ(QueryText(db.handle(), "PRAGMA foreign_keys"), "1");
  }
  Database db(tmp.path(), Database::Mode::kReadWrite);
  EXPECT_EQ(QueryText(db.handle(), "PRAGMA wal_autocheckpoint"), "10000");
}

// CreateWith: the file appears with what the filler wrote, or not at all.
TEST(Database, CreateWithMakesTheFileOnlyOnceFilled) {
  TempPath tmp("create_with");
  const std::string temp = tmp.path() + ".filling-" + std::to_string(getpid());
  Database::CreateWith(tmp.path(), [&](Database& db) {
    EXPECT_FALSE(std::filesystem::exists(tmp.path()));  // Not before it is filled.
    test::WriteSmallRunHeader(&db);
  });
  EXPECT_FALSE(std::filesystem::exists(temp));
  EXPECT_FALSE(std::filesystem::exists(temp + "-wal"));
  {
    const Database db(tmp.path(), Database::Mode::kReadOnly);
    ASSERT_TRUE(db.ReadRun().has_value());
    EXPECT_EQ(db.ReadRun()->program_version, "test");
    EXPECT_EQ(db.ReadCameras().size(), 1u);
    EXPECT_EQ(db.IntegrityCheck(), "ok");
  }
  // An existing file is refused, and stays as it was.
  EXPECT_THROW(Database::CreateWith(tmp.path(), [](Database&) {}), InputError);
  EXPECT_TRUE(Database(tmp.path(), Database::Mode::kReadOnly).ReadRun().has_value());
}

TEST(Database, CreateWithLeavesNothingWhenTheFillerThrows) {
  TempPath tmp("create_with_throw");
  EXPECT_THROW(Database::CreateWith(tmp.path(),
                                    [](Database&) { throw std::runtime_error("no"); }),
               std::runtime_error);
  EXPECT_FALSE(std::filesystem::exists(tmp.path()));
  EXPECT_FALSE(
      std::filesystem::exists(tmp.path() + ".filling-" + std::to_string(getpid())));
}

TEST(Database, StatementProfilesCountWhatTheWritesDid) {
  Database db(":memory:", Database::Mode::kCreate);
  WriteParents(&db);
  const int64_t pages_before = db.PagesWritten();
  for (frame_t i = 0; i < 3; ++i) db.WriteFrame(test::MakeFrameRecord(i, FrameStatus::kTracked));
  db.WriteObservations({});
  const std::vector<StatementProfile> profiles = db.StatementProfiles();
  auto find = [&](const std::string& prefix) -> const StatementProfile* {
    for (const StatementProfile& p : profiles) {
      if (p.sql.rfind(prefix, 0) == 0) return &p;
    }
    return nullptr;
  };
  const StatementProfile* frames = find("INSERT INTO frames ");
  ASSERT_NE(frames, nullptr);
  EXPECT_EQ(frames->executions, 3);
  EXPECT_EQ(frames->rows_changed, 3);
  EXPECT_GT(frames->bytes_bound, 3 * 8 * 20);  // 30 parameters, most of them numbers.
  EXPECT_GE(frames->step_ms, 0);
  const StatementProfile* features = find("INSERT INTO frame_features ");
  ASSERT_NE(features, nullptr);
  // 40 keypoints of 24 bytes and 40 descriptors of 32, plus two ids.
  EXPECT_EQ(features->bytes_bound, 3 * (40 * 24 + 40 * 32 + 16));
  // Statements that never ran are left out; the order is by time.
  EXPECT_EQ(find("INSERT INTO observations"), nullptr);
  EXPECT_EQ(find("INSERT OR REPLACE INTO observations"), nullptr);
  for (size_t i = 1; i < profiles.size(); ++i) {
    EXPECT_GE(profiles[i - 1].step_ms, profiles[i].step_ms);
  }
  EXPECT_GE(db.PagesWritten(), pages_before);
  EXPECT_EQ(db.PageSize(), 4096);
}

TEST(Database, CompletenessFromTheView) {
  Database db(":memory:", Database::Mode::kCreate);
  WriteParents(&db);
  const FrameStatus statuses[] = {FrameStatus::kTracked, FrameStatus::kTracked,
                                  FrameStatus::kLost,    FrameStatus::kLost,
                                  FrameStatus::kLost,    FrameStatus::kTracked,
                                  FrameStatus::kLost,    FrameStatus::kTracked};
  for (frame_t i = 0; i < 8; ++i) db.WriteFrame(MakeFrameRecord(i, statuses[i]));
  db.UpdateFrameRecovered(2, 0, MakePose(2), 10, false);
  db.UpdateFrameUnrecoverable(6, FailureReason::kPnpFailed, 5);
  const Completeness c = db.ReadCompleteness();
  EXPECT_EQ(c.frames, 8);
  EXPECT_EQ(c.tracked, 4);
  EXPECT_EQ(c.recovered, 1);
  EXPECT_EQ(c.untracked, 3);
  EXPECT_DOUBLE_EQ(*c.online_tcr, 4.0 / 8.0);
  EXPECT_DOUBLE_EQ(*c.overall_tcr, 5.0 / 8.0);
}

TEST(Database, ConstraintViolationsAreErrorsNamingTheFile) {
  TempPath tmp("constraint");
  Database db(tmp.path(), Database::Mode::kCreate);
  WriteParents(&db);
  // A tracked frame without a final pose breaks the frames CHECK.
  FrameRecord no_pose = MakeFrameRecord(0, FrameStatus::kTracked);
  no_pose.cam_from_world.reset();
  ExpectError<CheckError>([&] { db.WriteFrame(no_pose); }, {tmp.path(), "constraint"});
  // A status code the lookup table does not hold.
  FrameRecord bad_status = MakeFrameRecord(1, FrameStatus::kLost);
  bad_status.status = static_cast<FrameStatus>(42);
  ExpectError<CheckError>([&] { db.WriteFrame(bad_status); }, {tmp.path(), "constraint"});
  // The same frame id twice.
  db.WriteFrame(MakeFrameRecord(2, FrameStatus::kTracked));
  ExpectError<CheckError>([&] { db.WriteFrame(MakeFrameRecord(2, FrameStatus::kTracked)); },
                          {tmp.path(), "UNIQUE"});
  // A frame match kind outside the CHECK list.
  FrameRecord bad_kind = MakeFrameRecord(3, FrameStatus::kTracked);
  bad_kind.frame_matches[0].kind = "neighbour";
  ExpectError<CheckError>([&] { db.WriteFrame(bad_kind); }, {tmp.path(), "constraint"});
  // A lost frame without a reason is refused before SQL.
  FrameRecord no_reason = MakeFrameRecord(4, FrameStatus::kLost);
  no_reason.reason = FailureReason::kNone;
  EXPECT_THROW(db.WriteFrame(no_reason), CheckError);
  EXPECT_EQ(db.ReadFrames().size(), 2u);  // Frame 2, and frame 3's row (no transaction).
}

TEST(Database, TransactionsCommitOrRollBack) {
  Database db(":memory:", Database::Mode::kCreate);
  WriteParents(&db);
  {
    Database::Transaction t(&db);
    db.WriteFrame(MakeFrameRecord(0, FrameStatus::kTracked));
    EXPECT_THROW(Database::Transaction nested(&db), CheckError);
  }  // Rolled back.
  EXPECT_FALSE(db.ReadFrameRow(0).has_value());
  EXPECT_EQ(QueryText(db.handle(), "SELECT count(*) FROM frame_features"), "0");
  {
    Database::Transaction t(&db);
    db.WriteFrame(MakeFrameRecord(0, FrameStatus::kTracked));
    t.Commit();
    EXPECT_THROW(t.Commit(), CheckError);
  }
  EXPECT_TRUE(db.ReadFrameRow(0).has_value());
  // A failure inside a transaction takes the whole frame with it.
  {
    Database::Transaction t(&db);
    FrameRecord bad = MakeFrameRecord(1, FrameStatus::kTracked);
    bad.frame_matches[0].kind = "bogus";  // Fails after the frames row.
    EXPECT_THROW(db.WriteFrame(bad), CheckError);
  }
  EXPECT_FALSE(db.ReadFrameRow(1).has_value());
}

TEST(Database, FileRoundTripAndReadOnly) {
  TempPath tmp("file");
  const FrameRecord f = MakeFrameRecord(0, FrameStatus::kTracked, 100);
  {
    Database db(tmp.path(), Database::Mode::kCreate);
    EXPECT_EQ(QueryText(db.handle(), "PRAGMA journal_mode"), "wal");
    EXPECT_EQ(QueryText(db.handle(), "PRAGMA synchronous"), "1");  // NORMAL
    WriteParents(&db);
    db.WriteFrame(f);
  }
  {
    Database db(tmp.path(), Database::Mode::kReadOnly);
    ExpectSameRecord(*db.ReadFrameRecord(0), f);
    EXPECT_EQ(db.ReadCameras().size(), 1u);
    // Writing through a read-only connection names the file.
    ExpectError<InputError>([&] { db.WriteEvent({EventType::kResume, 0, 0, ""}); },
                            {tmp.path(), "readonly"});
  }
  {
    Database db(tmp.path(), Database::Mode::kReadWrite);
    db.WriteEvent({EventType::kResume, 1, 0, "resumed"});
    EXPECT_EQ(db.ReadEvents().size(), 1u);
    EXPECT_EQ(db.IntegrityCheck(), "ok");
  }
}

TEST(Database, MalformedBlobInFileIsAnInputError) {
  TempPath tmp("blob");
  {
    Database db(tmp.path(), Database::Mode::kCreate);
    WriteParents(&db);
    db.WriteFrame(MakeFrameRecord(5, FrameStatus::kTracked, 2));
    // Keep the size valid (the schema checks it) but make octave 0.5.
    std::vector<uint8_t> blob(48, 0);
    const uint8_t half[4] = {0x00, 0x00, 0x00, 0x3f};
    std::memcpy(blob.data() + 20, half, 4);
    sqlite3_stmt* s = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(db.handle(),
                                 "UPDATE frame_features SET keypoints = ?1 WHERE frame_id = 5",
                                 -1, &s, nullptr),
              SQLITE_OK);
    sqlite3_bind_blob(s, 1, blob.data(), 48, SQLITE_STATIC);
    ASSERT_EQ(sqlite3_step(s), SQLITE_DONE);
    sqlite3_finalize(s);
  }
  Database db(tmp.path(), Database::Mode::kReadOnly);
  ExpectError<InputError>([&] { db.ReadFrameRecord(5); },
                          {tmp.path(), "frame 5 keypoints", "octave"});
}

// The merge of the tests below: s != 1, a rotation about a skew axis.
MapMergeRecord MakeMerge(map_t from, map_t into) {
  MapMergeRecord m;
  m.from_map_id = from;
  m.into_map_id = into;
  m.frame_id = 12;
  m.into_keyframe_id = 3;
  m.into_from_from.scale = 2.5;
  m.into_from_from.rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, -2, 0.5).normalized()));
  m.into_from_from.translation = Eigen::Vector3d(0.3, -1.2, 4.0);
  m.num_inliers = 57;
  return m;
}

MapPointRecord MakePoint(point3d_t id, map_t map_id, bool culled = false) {
  MapPointRecord p;
  p.point_id = id;
  p.map_id = map_id;
  p.position = Eigen::Vector3d(0.1 * static_cast<double>(id), -0.5, 3.0 + 0.01 * id);
  p.created_frame_id = 0;
  p.culled = culled;
  return p;
}

// Maps 0 (the older map), 1 (the active one) and 2 (another): frames 0-5 in
// map 0 (5 lost), 10-16 in map 1 (15 lost with a rough pose, 16 lost
// without), 20-21 in map 2; points 100-101, 110-111 (111 culled), 120.
void WriteThreeMaps(Database* db) {
  WriteParents(db);
  db->WriteMap({2, 20, MapReason::kReinit});
  for (frame_t i = 0; i < 6; ++i) {
    db->WriteFrame(MakeFrameRecord(i, i < 5 ? FrameStatus::kTracked : FrameStatus::kLost, 8, 0));
  }
  for (frame_t i = 10; i < 17; ++i) {
    FrameRecord f = MakeFrameRecord(i, i < 15 ? FrameStatus::kTracked : FrameStatus::kLost, 8, 1);
    if (i == 16) f.rough_cam_from_world.reset();
    db->WriteFrame(f);
  }
  for (frame_t i = 20; i < 22; ++i) db->WriteFrame(MakeFrameRecord(i, FrameStatus::kTracked, 8, 2));
  for (const MapPointRecord& p : {MakePoint(100, 0), MakePoint(101, 0), MakePoint(110, 1),
                                  MakePoint(111, 1, true), MakePoint(120, 2)}) {
    db->WriteMapPoint(p);
  }
  db->WriteObservations({{110, 10, 1}, {110, 11, 2}, {111, 12, 3}, {100, 0, 4}});
}

std::vector<map_t> MapIdsAtEnd(const Database& db) {
  std::vector<map_t> ids;
  for (const MapAtEnd& m : db.ReadMapsAtEnd()) ids.push_back(m.map_id);
  return ids;
}

// s * (cam_from_world * x) == cam_from_new * (new_from_old * x) for a few
// world points x: the camera sees the same rays, its depths in the new scale.
void ExpectSameCamera(const Rigid3d& cam_from_world, const Rigid3d& cam_from_new,
                      const Sim3d& new_from_old) {
  EXPECT_NEAR(cam_from_new.rotation.norm(), 1.0, 1e-15);
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1.5, -2, 7),
                                   Eigen::Vector3d(-3, 0.25, 1)}) {
    const Eigen::Vector3d expected = new_from_old.scale * (cam_from_world * x);
    EXPECT_LT((cam_from_new * (new_from_old * x) - expected).norm(), 1e-12 * expected.norm())
        << x.transpose();
  }
}

TEST(Database, MapMergeMovesFramesAndPointsIntoTheOlderMap) {
  TempPath tmp("merge");
  const MapMergeRecord merge = MakeMerge(1, 0);
  const Sim3d& s = merge.into_from_from;
  std::vector<FrameRow> before;
  std::vector<MapPointRecord> points_before;
  {
    Database db(tmp.path(), Database::Mode::kCreate);
    WriteThreeMaps(&db);
    before = db.ReadFrames();
    points_before = db.ReadMapPoints();
    Database::Transaction t(&db);
    db.WriteMapMerge(merge);
    db.WriteEvent({EventType::kMerge, merge.frame_id, 0, "map 1 into map 0"});
    t.Commit();
  }
  const Database db(tmp.path(), Database::Mode::kReadOnly);
  EXPECT_EQ(db.IntegrityCheck(), "ok");
  const std::vector<FrameRow> after = db.ReadFrames();
  ASSERT_EQ(after.size(), before.size());
  for (size_t i = 0; i < after.size(); ++i) {
    const FrameRow& a = before[i];
    const FrameRow& b = after[i];
    SCOPED_TRACE(a.frame_id);
    EXPECT_EQ(b.status, a.status);
    EXPECT_EQ(b.reason, a.reason);
    EXPECT_EQ(b.num_keypoints, a.num_keypoints);
    EXPECT_EQ(b.is_keyframe, a.is_keyframe);
    if (a.map_id != 1) {  // Other maps' rows: untouched, bit for bit.
      EXPECT_EQ(b.map_id, a.map_id);
      ExpectSamePose(b.cam_from_world, a.cam_from_world);
      ExpectSamePose(b.rough_cam_from_world, a.rough_cam_from_world);
      continue;
    }
    EXPECT_EQ(b.map_id, 0);
    // NULL poses stay NULL (lost frame 15's final pose; 16's both).
    ASSERT_EQ(b.cam_from_world.has_value(), a.cam_from_world.has_value());
    ASSERT_EQ(b.rough_cam_from_world.has_value(), a.rough_cam_from_world.has_value());
    if (a.cam_from_world) ExpectSameCamera(*a.cam_from_world, *b.cam_from_world, s);
    if (a.rough_cam_from_world) {
      ExpectSameCamera(*a.rough_cam_from_world, *b.rough_cam_from_world, s);
    }
  }
  EXPECT_FALSE(after[11].cam_from_world.has_value());  // Frame 15.
  EXPECT_TRUE(after[11].rough_cam_from_world.has_value());
  EXPECT_FALSE(after[12].rough_cam_from_world.has_value());  // Frame 16.

  const std::vector<MapPointRecord> points = db.ReadMapPoints();
  ASSERT_EQ(points.size(), points_before.size());
  for (size_t i = 0; i < points.size(); ++i) {
    SCOPED_TRACE(points[i].point_id);
    EXPECT_EQ(points[i].culled, points_before[i].culled);
    if (points_before[i].map_id != 1) {
      EXPECT_EQ(points[i].map_id, points_before[i].map_id);
      EXPECT_EQ(points[i].position, points_before[i].position);
    } else {
      EXPECT_EQ(points[i].map_id, 0);
      EXPECT_LT((points[i].position - s * points_before[i].position).norm(), 1e-12);
    }
  }
  EXPECT_EQ(db.ReadMapPoints(1).size(), 0u);
  EXPECT_EQ(db.ReadMapPoints(0).size(), 4u);  // 100, 101, 110, 111.
  // A moved frame still sees a moved point along the same ray.
  const Eigen::Vector3d ray_before = *before[7].cam_from_world * points_before[2].position;
  const Eigen::Vector3d ray_after = *after[7].cam_from_world * points[2].position;
  EXPECT_LT((ray_after - s.scale * ray_before).norm(), 1e-12 * ray_after.norm());
  EXPECT_EQ(db.ReadObservations().size(), 4u);
  EXPECT_EQ(db.ReadMaps().size(), 3u);  // Map 1's row stays: the history.
}

TEST(Database, MapMergesReadBackAndMapsAtEndCountTheSurvivors) {
  Database db(":memory:", Database::Mode::kCreate);
  WriteThreeMaps(&db);
  EXPECT_TRUE(db.ReadMapMerges().empty());
  EXPECT_EQ(MapIdsAtEnd(db), (std::vector<map_t>{0, 1, 2}));
  MapMergeRecord merge = MakeMerge(1, 0);
  // A quaternion that is not quite unit reads back as written.
  merge.into_from_from.rotation.coeffs() *= 1.0 + 1e-9;
  db.WriteMapMerge(merge);
  const std::vector<MapMergeRecord> merges = db.ReadMapMerges();
  ASSERT_EQ(merges.size(), 1u);
  const MapMergeRecord& m = merges[0];
  EXPECT_EQ(m.from_map_id, 1);
  EXPECT_EQ(m.into_map_id, 0);
  EXPECT_EQ(m.frame_id, 12);
  EXPECT_EQ(m.into_keyframe_id, 3);
  EXPECT_EQ(m.num_inliers, 57);
  EXPECT_EQ(m.into_from_from.scale, merge.into_from_from.scale);
  EXPECT_EQ(m.into_from_from.rotation.coeffs(), merge.into_from_from.rotation.coeffs());
  EXPECT_EQ(m.into_from_from.translation, merge.into_from_from.translation);
  EXPECT_TRUE(db.ReadMapMerges(2).empty());

  // Map 0 holds its 6 frames and map 1's 7; 5, 15 and 16 are lost.
  const std::vector<MapAtEnd> maps = db.ReadMapsAtEnd();
  ASSERT_EQ(maps.size(), 2u);
  EXPECT_EQ(maps[0].map_id, 0);
  EXPECT_EQ(maps[0].reason, MapReason::kInit);
  EXPECT_EQ(maps[0].frames, 13);
  EXPECT_EQ(maps[0].posed_frames, 10);
  EXPECT_EQ(maps[0].keyframes, 4);  // The flags of 0, 5, 10 and 15 (every fifth id).
  EXPECT_EQ(maps[1].map_id, 2);
  EXPECT_EQ(maps[1].created_frame_id, 20);
  EXPECT_EQ(maps[1].frames, 2);
  EXPECT_EQ(maps[1].posed_frames, 2);
  EXPECT_EQ(QueryText(db.handle(), "SELECT count(*) FROM maps_at_end"), "2");
  db.WriteMapMerge(MakeMerge(2, 0));
  EXPECT_EQ(QueryText(db.handle(), "SELECT count(*) FROM maps_at_end"), "1");
  EXPECT_EQ(db.ReadMapMerges().size(), 2u);
  EXPECT_EQ(db.ReadMapsAtEnd()[0].frames, 15);
}

TEST(Database, MapMergesTheSchemaRefusesMoveNothing) {
  Database db(":memory:", Database::Mode::kCreate);
  WriteThreeMaps(&db);
  MapMergeRecord bad = MakeMerge(1, 1);
  EXPECT_THROW(db.WriteMapMerge(bad), CheckError);  // Into itself.
  bad = MakeMerge(1, 0);
  bad.into_from_from.scale = 0;
  EXPECT_THROW(db.WriteMapMerge(bad), CheckError);
  bad = MakeMerge(1, 0);
  bad.into_from_from.rotation.coeffs().setZero();
  EXPECT_THROW(db.WriteMapMerge(bad), CheckError);
  ExpectError<CheckError>([&] { db.WriteMapMerge(MakeMerge(1, 99)); },  // No map 99.
                          {"FOREIGN KEY"});
  EXPECT_EQ(db.ReadMapPoints(1).size(), 2u);
  EXPECT_EQ(db.ReadFrameRow(10)->map_id, 1);
  db.WriteMapMerge(MakeMerge(1, 0));
  // A map is merged away once, and nothing merges into it after.
  ExpectError<CheckError>([&] { db.WriteMapMerge(MakeMerge(1, 2)); }, {"UNIQUE"});
  ExpectError<CheckError>([&] { db.WriteMapMerge(MakeMerge(2, 1)); }, {"map 1 was merged away"});
  EXPECT_EQ(db.ReadMapMerges().size(), 1u);
  EXPECT_EQ(db.ReadFrameRow(20)->map_id, 2);
}

TEST(Database, MergeEventsAreAccepted) {
  Database db(":memory:", Database::Mode::kCreate);
  WriteParents(&db);
  db.WriteEvent({EventType::kMerge, 25, 0, "map 1 into map 0 at keyframe 3"});
  const std::vector<EventRecord> events = db.ReadEvents();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].type, EventType::kMerge);
  EXPECT_EQ(events[0].detail, "map 1 into map 0 at keyframe 3");
  EXPECT_EQ(QueryText(db.handle(), "SELECT type FROM events"), "merge");
  EXPECT_THAT(QueryText(db.handle(), "SELECT description FROM event_types WHERE code = 'merge'"),
              HasSubstr("moved into it"));
}

// slamdb_run --map: the later run ends with the map it loaded and its own
// maps; merges and frames of the earlier run do not count.
TEST(Database, MapsAtEndOfALaterRunHoldTheLoadedMap) {
  Database db(":memory:", Database::Mode::kCreate);
  WriteThreeMaps(&db);
  db.WriteMapMerge(MakeMerge(1, 0));
  RunInfo second;
  second.run_id = 2;
  second.program_version = "slamdb 0.1.0";
  db.WriteRun(second);
  db.WriteEvent({EventType::kMapLoaded, kInvalidFrameId, 0, "map 0 of base.db"});
  db.WriteMap({3, 40, MapReason::kReinit});
  for (frame_t i = 30; i < 34; ++i) db.WriteFrame(MakeFrameRecord(i, FrameStatus::kTracked, 8, 0));
  for (frame_t i = 40; i < 43; ++i) db.WriteFrame(MakeFrameRecord(i, FrameStatus::kTracked, 8, 3));
  EXPECT_EQ(MapIdsAtEnd(db), (std::vector<map_t>{0, 3}));
  EXPECT_EQ(db.ReadMapsAtEnd()[0].frames, 4);  // The later run's frames only.
  MapMergeRecord merge = MakeMerge(3, 0);
  merge.frame_id = 42;
  db.WriteMapMerge(merge);
  EXPECT_EQ(MapIdsAtEnd(db), (std::vector<map_t>{0}));
  EXPECT_EQ(db.ReadMapsAtEnd()[0].frames, 7);
  ASSERT_EQ(db.ReadMapMerges().size(), 1u);
  EXPECT_EQ(db.ReadMapMerges()[0].from_map_id, 3);
  ASSERT_EQ(db.ReadMapMerges(1).size(), 1u);
  EXPECT_EQ(db.ReadMapMerges(1)[0].from_map_id, 1);
}

TEST(Database, OpenErrorsNameTheFile) {
  // Missing file.
  TempPath missing("missing");
  ExpectError<InputError>([&] { Database db(missing.path(), Database::Mode::kReadOnly); },
                          {missing.path(), "no such file"});
  ExpectError<InputError>([&] { Database db(missing.path(), Database::Mode::kReadWrite); },
                          {missing.path(), "no such file"});

  // Existing file on create.
  TempPath existing("existing");
  { Database db(existing.path(), Database::Mode::kCreate); }
  ExpectError<InputError>([&] { Database db(existing.path(), Database::Mode::kCreate); },
                          {existing.path(), "already exists"});

  // Not SQLite at all.
  TempPath text("text");
  {
    std::ofstream out(text.path());
    out << "timestamp tx ty tz qx qy qz qw\n" << std::string(2000, 'x') << "\n";
  }
  ExpectError<InputError>([&] { Database db(text.path(), Database::Mode::kReadOnly); },
                          {text.path() + ": file is not a database"});

  // SQLite, but another application's database.
  TempPath foreign("foreign");
  {
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(foreign.path().c_str(), &raw), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(raw, "CREATE TABLE images (id INTEGER PRIMARY KEY, name TEXT);",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(raw);
  }
  ExpectError<InputError>([&] { Database db(foreign.path(), Database::Mode::kReadWrite); },
                          {foreign.path() + ": not a slamdb database"});

  // A slamdb database of another schema version.
  TempPath other("version");
  { Database db(other.path(), Database::Mode::kCreate); }
  {
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(other.path().c_str(), &raw), SQLITE_OK);
    const std::string pragma =
        "PRAGMA user_version = " + std::to_string(Database::kSchemaVersion + 1) + ";";
    ASSERT_EQ(sqlite3_exec(raw, pragma.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(raw);
  }
  ExpectError<InputError>([&] { Database db(other.path(), Database::Mode::kReadOnly); },
                          {other.path() + ": schema version " +
                           std::to_string(Database::kSchemaVersion + 1) +
                           ", this slamdb reads version " +
                           std::to_string(Database::kSchemaVersion)});

  // Creating in a folder that does not exist leaves nothing behind.
  const std::string nowhere = missing.path() + ".d/run.db";
  ExpectError<InputError>([&] { Database db(nowhere, Database::Mode::kCreate); }, {nowhere});
  EXPECT_FALSE(PathExists(nowhere));
}

}  // namespace
}  // namespace slamdb
