#include "db/map_delta_batch.h"

#include <algorithm>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "db/database_writer.h"
#include "db/db_test_util.h"

namespace slamdb {
namespace {

using test::MakeFrameRecord;
using test::TempPath;

constexpr int kFrames = 6;
constexpr int kPoints = 40;

void WriteParents(Database* db) {
  test::WriteSmallRunHeader(db);
  for (frame_t i = 0; i < kFrames; ++i) db->WriteFrame(MakeFrameRecord(i, FrameStatus::kTracked));
}

// Random deltas that are valid one after another, as MapEditor::Finish makes
// them: each list disjoint from the others, culls and erases of what exists.
class DeltaGenerator {
 public:
  explicit DeltaGenerator(uint32_t seed) : rng_(seed) {}

  MapDelta Next() {
    MapDelta d;
    d.map_id = 0;
    std::set<point3d_t> touched;
    for (int i = 0; i < 12; ++i) {
      const point3d_t id = Uniform(kPoints);
      if (!touched.insert(id).second) continue;
      if (live_.count(id) && Uniform(4) == 0) {
        d.culled_points.push_back(id);
        live_.erase(id);
        continue;
      }
      MapPointRecord p;
      p.point_id = id;
      p.map_id = 0;
      p.position = Eigen::Vector3d(Uniform(100), Uniform(100), 0.25 * Uniform(8));
      p.created_frame_id = Uniform(kFrames);
      p.descriptor[0] = static_cast<uint8_t>(Uniform(256));
      d.upserted_points.push_back(p);
      live_.insert(id);
      existed_.insert(id);
    }
    // An erased keyframe loses all its observations (MapEditor::EraseKeyframe)
    // and gains none in the same delta.
    const frame_t kf = Uniform(kFrames);
    const bool erase_kf = Uniform(2) == 0;
    std::set<std::pair<point3d_t, frame_t>> keys;
    for (int i = 0; i < 15; ++i) {
      const std::pair<point3d_t, frame_t> key{Uniform(kPoints), Uniform(kFrames)};
      if (!existed_.count(key.first) || (erase_kf && key.second == kf) ||
          !keys.insert(key).second) {
        continue;
      }
      if (Uniform(3) == 0) {
        d.erased_observations.push_back(key);
        observed_.erase(key);
      } else {
        d.added_observations.push_back({key.first, key.second, Uniform(40)});
        observed_.insert(key);
      }
    }
    if (erase_kf) {
      for (auto it = observed_.begin(); it != observed_.end();) {
        if (it->second == kf) {
          d.erased_observations.push_back(*it);
          it = observed_.erase(it);
        } else {
          ++it;
        }
      }
      std::sort(d.erased_observations.begin(), d.erased_observations.end());
    }
    (erase_kf ? d.erased_keyframes : d.new_keyframes).push_back(kf);
    d.keyframe_poses.emplace_back(Uniform(kFrames), test::MakePose(Uniform(10)));
    return d;
  }

 private:
  int Uniform(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }
  std::mt19937 rng_;
  std::set<point3d_t> live_;
  std::set<point3d_t> existed_;  // Rows exist (culled points keep theirs).
  std::set<std::pair<point3d_t, frame_t>> observed_;  // Observation rows.
};

// The delta calls of app's WriteMapDelta, one delta at a time.
void WriteOneByOne(const MapDelta& d, Database* db) {
  for (const MapPointRecord& p : d.upserted_points) db->WriteMapPoint(p);
  db->WriteObservations(d.added_observations);
  for (const auto& [point_id, frame_id] : d.erased_observations) {
    db->DeleteObservation(point_id, frame_id);
  }
  for (point3d_t id : d.culled_points) db->MarkPointCulled(id);
  for (frame_t id : d.new_keyframes) db->UpdateKeyframeFlag(id, true);
  for (frame_t id : d.erased_keyframes) db->UpdateKeyframeFlag(id, false);
  for (const auto& [frame_id, pose] : d.keyframe_poses) db->UpdateFramePose(frame_id, pose);
}

TEST(MapDeltaBatch, FoldedDeltasWriteWhatTheDeltasOneByOneWrite) {
  for (uint32_t seed = 1; seed <= 20; ++seed) {
    SCOPED_TRACE(seed);
    Database one_by_one(":memory:", Database::Mode::kCreate);
    Database folded(":memory:", Database::Mode::kCreate);
    WriteParents(&one_by_one);
    WriteParents(&folded);
    DeltaGenerator generator(seed);
    // Batches of 1 to 6 deltas, each batch folded into one write.
    for (int batch = 0; batch < 8; ++batch) {
      MapDeltaBatch b;
      for (int i = 0; i <= batch % 6; ++i) {
        const MapDelta d = generator.Next();
        WriteOneByOne(d, &one_by_one);
        b.Add(d);
      }
      EXPECT_EQ(b.num_deltas(), batch % 6 + 1);
      b.Write(&folded);
      ASSERT_EQ(test::DumpDatabase(folded.handle()), test::DumpDatabase(one_by_one.handle()));
    }
  }
}

TEST(MapDeltaBatch, APointMovedByEveryDeltaIsWrittenOnce) {
  Database db(":memory:", Database::Mode::kCreate);
  WriteParents(&db);
  MapDeltaBatch b;
  EXPECT_TRUE(b.empty());
  for (int i = 0; i < 5; ++i) {
    MapDelta d;
    MapPointRecord p;
    p.point_id = 3;
    p.map_id = 0;
    p.position = Eigen::Vector3d(i, 0, 1);
    d.upserted_points.push_back(p);
    d.added_observations.push_back({3, 1, i});
    b.Add(d);
  }
  EXPECT_FALSE(b.empty());
  b.Write(&db);
  const std::vector<StatementProfile> profiles = db.StatementProfiles();
  for (const StatementProfile& p : profiles) {
    if (p.sql.rfind("INSERT INTO map_points", 0) == 0 ||
        p.sql.rfind("INSERT OR REPLACE INTO observations", 0) == 0) {
      EXPECT_EQ(p.executions, 1) << p.sql;
    }
  }
  ASSERT_EQ(db.ReadMapPoints().size(), 1u);
  EXPECT_EQ(db.ReadMapPoints()[0].position.x(), 4);
  ASSERT_EQ(db.ReadObservations().size(), 1u);
  EXPECT_EQ(db.ReadObservations()[0].keypoint_idx, 4);
}

int64_t Executions(const Database& db, const std::string& sql_prefix) {
  for (const StatementProfile& p : db.StatementProfiles()) {
    if (p.sql.rfind(sql_prefix, 0) == 0) return p.executions;
  }
  return 0;
}

TEST(MapDeltaBatch, AnErasedKeyframeLosesItsObservationsInOneStatement) {
  Database db(":memory:", Database::Mode::kCreate);
  WriteParents(&db);
  MapDelta made;
  for (point3d_t id = 0; id < 10; ++id) {
    MapPointRecord p;
    p.point_id = id;
    p.map_id = 0;
    made.upserted_points.push_back(p);
    made.added_observations.push_back({id, 2, static_cast<int32_t>(id)});
    made.added_observations.push_back({id, 3, static_cast<int32_t>(id)});
  }
  made.new_keyframes = {2, 3};
  MapDeltaBatch first;
  first.Add(made);
  first.Write(&db);
  ASSERT_EQ(db.ReadObservationsOfFrame(2).size(), 10u);

  // Keyframe 2 erased: its observations, one of which an earlier delta of
  // the batch moved, and an observation of keyframe 3.
  MapDeltaBatch second;
  MapDelta moved;
  moved.added_observations.push_back({4, 2, 20});
  second.Add(moved);
  MapDelta erased;
  for (point3d_t id = 0; id < 10; ++id) erased.erased_observations.emplace_back(id, 2);
  erased.erased_observations.emplace_back(5, 3);
  erased.erased_keyframes = {2};
  second.Add(erased);
  const int64_t row_deletes = Executions(db, "DELETE FROM observations WHERE point_id");
  second.Write(&db);
  EXPECT_EQ(Executions(db, "DELETE FROM observations WHERE frame_id"), 1);
  EXPECT_EQ(Executions(db, "DELETE FROM observations WHERE point_id") - row_deletes, 1);
  EXPECT_TRUE(db.ReadObservationsOfFrame(2).empty());
  EXPECT_EQ(db.ReadObservationsOfFrame(3).size(), 9u);
  EXPECT_FALSE(db.ReadFrameRow(2)->is_keyframe);
}

// Through the writer on a real file, threaded and sequential: deltas between
// frames and other jobs give the database the jobs one by one give.
TEST(MapDeltaBatch, WriterFoldsDeltasAndWritesTheSameDatabase) {
  std::string dumps[3];
  for (int mode = 0; mode < 3; ++mode) {
    TempPath tmp("deltas");
    Database db(tmp.path(), Database::Mode::kCreate);
    WriteParents(&db);
    DatabaseWriterOptions options;
    options.batch_frames = 3;
    options.batch_ms = 1e6;
    DatabaseWriter writer(&db, options, /*threaded=*/mode == 1);
    DeltaGenerator generator(7);
    for (frame_t i = kFrames; i < kFrames + 20; ++i) {
      writer.PushFrame(MakeFrameRecord(i, FrameStatus::kTracked));
      for (int k = 0; k < 1 + i % 3; ++k) {
        MapDelta d = generator.Next();
        if (mode == 2) {  // The reference: each delta a plain job.
          writer.Push([d](Database& db) { WriteOneByOne(d, &db); });
        } else {
          writer.PushMapDelta(std::move(d));
        }
      }
      if (i % 7 == 0) writer.Push([i](Database& db) { db.WriteEvent({EventType::kLost, i, 0, ""}); });
    }
    writer.Close();
    EXPECT_EQ(db.IntegrityCheck(), "ok");
    dumps[mode] = test::DumpDatabase(db.handle());
  }
  EXPECT_EQ(dumps[0], dumps[2]);
  EXPECT_EQ(dumps[1], dumps[2]);
}

}  // namespace
}  // namespace slamdb
