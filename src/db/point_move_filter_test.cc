#include "db/point_move_filter.h"

#include <map>
#include <random>

#include <gtest/gtest.h>

#include "db/database_writer.h"
#include "db/db_test_util.h"
#include "db/map_delta_batch.h"

namespace slamdb {
namespace {

using test::MakeFrameRecord;
using test::TempPath;

void WriteParents(Database* db) {
  test::WriteSmallRunHeader(db);
}

MapPointRecord Point(point3d_t id, double x) {
  MapPointRecord p;
  p.point_id = id;
  p.map_id = 0;
  p.position = Eigen::Vector3d(x, 0, 1);
  p.created_frame_id = 0;
  return p;
}

TEST(PointMoveFilter, NewPointsAreWrittenSmallMovesDeferredUntilTheyAddUp) {
  PointMoveFilter filter(0.01);
  EXPECT_FALSE(filter.Defer(Point(1, 0)));  // New.
  EXPECT_TRUE(filter.Defer(Point(1, 0.004)));
  EXPECT_TRUE(filter.Defer(Point(1, 0.008)));
  EXPECT_EQ(filter.num_deferred(), 1u);
  // 0.012 from the written 0: written, nothing deferred any more.
  EXPECT_FALSE(filter.Defer(Point(1, 0.012)));
  EXPECT_FALSE(filter.has_deferred());
  EXPECT_TRUE(filter.Defer(Point(1, 0.02)));  // 0.008 from 0.012.
  EXPECT_FALSE(filter.Defer(Point(1, -0.1)));  // A real move.
}

TEST(PointMoveFilter, OtherChangesAreWrittenAtOnce) {
  PointMoveFilter filter(1.0);
  filter.Defer(Point(1, 0));
  MapPointRecord p = Point(1, 0.5);
  p.descriptor[3] = 7;
  EXPECT_FALSE(filter.Defer(p));
  p.map_id = 2;
  EXPECT_FALSE(filter.Defer(p));
  p.created_frame_id = 4;
  EXPECT_FALSE(filter.Defer(p));
  p.origin = PointOrigin::kRecovery;
  EXPECT_FALSE(filter.Defer(p));
  EXPECT_TRUE(filter.Defer(p));  // Now the same.
  p.culled = true;
  EXPECT_FALSE(filter.Defer(p));
  // Culled: not known as written any more, so an upsert is written.
  p.culled = false;
  EXPECT_FALSE(filter.Defer(p));
}

TEST(PointMoveFilter, ACullOfADeferredPointUpsertsItsLatestRecord) {
  PointMoveFilter filter(0.01);
  filter.Defer(Point(1, 0));
  filter.Defer(Point(2, 0));
  EXPECT_TRUE(filter.Defer(Point(1, 0.005)));
  const std::optional<MapPointRecord> culled = filter.TakeCulled(1);
  ASSERT_TRUE(culled.has_value());
  EXPECT_TRUE(culled->culled);
  EXPECT_EQ(culled->position.x(), 0.005);
  EXPECT_FALSE(filter.TakeCulled(2).has_value());  // Nothing deferred.
  EXPECT_FALSE(filter.has_deferred());
}

TEST(PointMoveFilter, TakeDeferredGivesTheLatestRecordsByIdAndCountsThemWritten) {
  PointMoveFilter filter(0.01);
  for (point3d_t id : {5, 3, 9}) filter.Defer(Point(id, 0));
  for (point3d_t id : {9, 5, 3}) EXPECT_TRUE(filter.Defer(Point(id, 0.006)));
  EXPECT_TRUE(filter.Defer(Point(5, 0.007)));
  const std::vector<MapPointRecord> points = filter.TakeDeferred();
  ASSERT_EQ(points.size(), 3u);
  EXPECT_EQ(points[0].point_id, 3);
  EXPECT_EQ(points[1].point_id, 5);
  EXPECT_EQ(points[1].position.x(), 0.007);
  EXPECT_EQ(points[2].point_id, 9);
  EXPECT_FALSE(filter.has_deferred());
  // Measured from the written 0.007 now: 0.015 is within 0.01.
  EXPECT_TRUE(filter.Defer(Point(5, 0.015)));
}

TEST(PointMoveFilter, ZeroDefersOnlyUpsertsThatChangeNothing) {
  PointMoveFilter filter(0);
  filter.Defer(Point(1, 0));
  EXPECT_TRUE(filter.Defer(Point(1, 0)));
  EXPECT_FALSE(filter.Defer(Point(1, 1e-12)));
}

// The writer on a file: a point moved a tiny amount by a later batch keeps
// its written position on disk (what a kill after that commit leaves), a
// later real move is written, and Close writes the deferred position.
TEST(PointMoveFilter, WriterDefersTinyMovesAndWritesThemAtClose) {
  TempPath tmp("point_moves");
  Database db(tmp.path(), Database::Mode::kCreate);
  WriteParents(&db);
  DatabaseWriterOptions options;
  options.batch_frames = 1;
  options.point_move_threshold = 0.01;
  DatabaseWriter writer(&db, options, /*threaded=*/false);
  auto position_on_disk = [&](point3d_t id) {
    const Database reader(tmp.path(), Database::Mode::kReadOnly);
    for (const MapPointRecord& p : reader.ReadMapPoints()) {
      if (p.point_id == id) return p.position.x();
    }
    return -1.0;
  };
  auto move = [&](frame_t frame_id, double x) {
    MapDelta d;
    d.map_id = 0;
    d.upserted_points.push_back(Point(1, x));
    if (frame_id == 0) d.added_observations.push_back({1, 0, 3});
    writer.PushMapDelta(std::move(d));
    writer.PushFrame(MakeFrameRecord(frame_id, FrameStatus::kTracked));  // Commits.
  };
  writer.PushFrame(MakeFrameRecord(100, FrameStatus::kTracked));
  move(0, 0.5);
  EXPECT_EQ(position_on_disk(1), 0.5);
  move(1, 0.505);  // Tiny: deferred.
  EXPECT_EQ(position_on_disk(1), 0.5);
  move(2, 0.6);  // Real: written.
  EXPECT_EQ(position_on_disk(1), 0.6);
  move(3, 0.601);
  EXPECT_EQ(position_on_disk(1), 0.6);
  // A job that is not a frame (a merge moves points) sees the deferred
  // position written.
  double seen_by_job = -1;
  writer.Push([&](Database& db) { seen_by_job = db.ReadMapPoints()[0].position.x(); });
  EXPECT_EQ(seen_by_job, 0.601);
  move(4, 0.602);
  EXPECT_EQ(position_on_disk(1), 0.601);
  writer.Close();
  EXPECT_EQ(position_on_disk(1), 0.602);
}


// A kill after any commit: the committed database (what a read-only
// connection sees, as after a SIGKILL) is intact, every observation names a
// point row, and every point is within the threshold of the position last
// pushed before the commit, with the flags pushed; after Close the points are
// those pushed.
TEST(PointMoveFilter, EveryCommitLeavesPointsWithinTheThreshold) {
  constexpr double kThreshold = 0.01;
  constexpr int kPoints = 60;
  TempPath tmp("point_moves_kill");
  Database db(tmp.path(), Database::Mode::kCreate);
  WriteParents(&db);
  DatabaseWriterOptions options;
  options.batch_frames = 2;
  options.point_move_threshold = kThreshold;
  DatabaseWriter writer(&db, options, /*threaded=*/false);
  std::mt19937 rng(3);
  auto uniform = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  std::map<point3d_t, MapPointRecord> pushed;  // The latest record of every point.
  int64_t checked = 0;
  int64_t deferred_seen = 0;
  for (frame_t f = 0; f < 60; ++f) {
    writer.PushFrame(MakeFrameRecord(f, FrameStatus::kTracked));
    const int64_t commits = writer.commits();
    for (int k = 0; k < 2; ++k) {
      MapDelta d;
      d.map_id = 0;
      for (point3d_t id = 0; id < kPoints; ++id) {
        auto it = pushed.find(id);
        if (it == pushed.end()) {
          if (uniform(0, 1) < 0.3) continue;
          MapPointRecord p = Point(id, uniform(-1, 1));
          p.created_frame_id = f;
          d.upserted_points.push_back(p);
          d.added_observations.push_back({id, f, static_cast<int32_t>(id)});
          pushed[id] = p;
          continue;
        }
        MapPointRecord& p = it->second;
        if (p.culled) continue;
        const double r = uniform(0, 1);
        if (r < 0.03) {
          d.culled_points.push_back(id);
          p.culled = true;
        } else if (r < 0.6) {  // Moves, most of them tiny.
          const double step = r < 0.5 ? 0.004 : 0.05;
          p.position += Eigen::Vector3d(uniform(-step, step), uniform(-step, step), 0);
          if (r > 0.58) p.descriptor[0] = static_cast<uint8_t>(p.descriptor[0] + 1);
          d.upserted_points.push_back(p);
        }
      }
      writer.PushMapDelta(std::move(d));
    }
    // Sequential: the next frame's push commits when the batch is full, so
    // check after the frames that committed.
    writer.PushFrame(MakeFrameRecord(1000 + f, FrameStatus::kTracked));
    if (writer.commits() == commits) continue;
    const Database reader(tmp.path(), Database::Mode::kReadOnly);
    ASSERT_EQ(reader.IntegrityCheck(), "ok");
    for (const Observation& o : reader.ReadObservations()) {
      ASSERT_TRUE(pushed.count(o.point_id)) << o.point_id;
    }
    const std::vector<MapPointRecord> on_disk = reader.ReadMapPoints();
    ASSERT_EQ(on_disk.size(), pushed.size());
    for (const MapPointRecord& p : on_disk) {
      const MapPointRecord& latest = pushed.at(p.point_id);
      EXPECT_LE((p.position - latest.position).norm(), kThreshold) << p.point_id;
      EXPECT_EQ(p.culled, latest.culled) << p.point_id;
      EXPECT_EQ(p.descriptor, latest.descriptor) << p.point_id;
      deferred_seen += p.position != latest.position;
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000);
  EXPECT_GT(deferred_seen, 100);  // The filter did defer moves.
  writer.Close();
  const std::vector<MapPointRecord> final_points = db.ReadMapPoints();
  ASSERT_EQ(final_points.size(), pushed.size());
  for (const MapPointRecord& p : final_points) {
    const MapPointRecord& latest = pushed.at(p.point_id);
    EXPECT_EQ(p.position, latest.position) << p.point_id;
    EXPECT_EQ(p.culled, latest.culled) << p.point_id;
  }
}

}  // namespace
}  // namespace slamdb
