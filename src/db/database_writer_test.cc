#include "db/database_writer.h"

#include <atomic>
#include <chrono>
#include <filesystem>
#include <stdexcept>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "db/db_test_util.h"
#include "util/check.h"

namespace slamdb {
namespace {

using ::testing::HasSubstr;
using test::MakeFrameRecord;
using test::TempPath;

void PushParents(DatabaseWriter* writer) {
  writer->Push([](Database& db) {
    RunInfo run;
    run.program_version = "slamdb test";
    run.started_at = "2024-05-01T12:00:00Z";
    run.config_yaml = "{}";
    db.WriteRun(run);
    Camera c;
    c.width = 640;
    c.height = 480;
    c.fx = c.fy = 500;
    c.cx = 320;
    c.cy = 240;
    db.WriteCamera(c);
  });
  writer->Push([](Database& db) { db.WriteMap({0, 0, MapReason::kInit}); });
  writer->Push([](Database& db) { db.WriteEvent({EventType::kInit, 0, 0, "test"}); });
}

// The job sequence of a small run: parents, 50 frames with map points and
// events in the middle of batches, a closing event.
void WriteRun(DatabaseWriter* writer) {
  PushParents(writer);
  for (frame_t i = 0; i < 50; ++i) {
    const FrameStatus status = (i >= 20 && i < 27) ? FrameStatus::kLost : FrameStatus::kTracked;
    writer->PushFrame(MakeFrameRecord(i, status));
    if (i % 10 == 4) {
      writer->Push([i](Database& db) {
        MapPointRecord p;
        p.point_id = i;
        p.map_id = 0;
        p.position = Eigen::Vector3d(0.5 * static_cast<double>(i), 1, 2);
        p.created_frame_id = i;
        db.WriteMapPoint(p);
        db.WriteObservations({{i, i, 3}});
      });
    }
  }
  writer->Push([](Database& db) { db.WriteEvent({EventType::kLost, 20, 0, ""}); });
}

std::string WriteAndDump(bool threaded, int64_t* commits) {
  Database db(":memory:", Database::Mode::kCreate);
  DatabaseWriterOptions options;
  options.batch_frames = 10;
  options.batch_ms = 1e6;  // Frames decide the batches in both modes here.
  DatabaseWriter writer(&db, options, threaded);
  WriteRun(&writer);
  writer.Close();
  EXPECT_EQ(writer.frames_written(), 50);
  *commits = writer.commits();
  return test::DumpDatabase(db.handle());
}

TEST(DatabaseWriter, ThreadedAndSequentialWriteIdenticalDatabases) {
  int64_t threaded_commits = 0;
  int64_t sequential_commits = 0;
  const std::string threaded = WriteAndDump(true, &threaded_commits);
  const std::string sequential = WriteAndDump(false, &sequential_commits);
  EXPECT_EQ(threaded, sequential);
  EXPECT_THAT(threaded, HasSubstr("table frame_features"));
  EXPECT_GT(threaded.size(), 50u * 40u * 56u * 2u);  // The blobs are in (as hex).
  // 5 batches of 10 frames, then the closing event in a batch of its own.
  EXPECT_EQ(sequential_commits, 6);
  EXPECT_EQ(threaded_commits, 6);
}

// Threaded on a file: the checkpoint thread copies the WAL into the file
// while the writer still writes (the writer's commits do not), and after
// Close the connection checkpoints at its commits again.
TEST(DatabaseWriter, ThreadedCheckpointsOnAThreadOfItsOwn) {
  TempPath tmp("checkpoints");
  Database db(tmp.path(), Database::Mode::kCreate);
  const std::string wal = tmp.path() + "-wal";
  DatabaseWriterOptions options;
  options.batch_frames = 10;
  {
    DatabaseWriter writer(&db, options, /*threaded=*/true);
    PushParents(&writer);
    // 1,500 keypoints: 84 KB of features a frame, 10,000 pages in ~480 frames.
    frame_t f = 0;
    for (; f < 700; ++f) writer.PushFrame(MakeFrameRecord(f, FrameStatus::kTracked, 1500));
    writer.Flush();
    for (int i = 0; i < 200 && writer.checkpoints() == 0; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    EXPECT_GE(writer.checkpoints(), 1);
    // The checkpoint copied the pages into the file: it is much larger than
    // the schema alone while the writer is open.
    EXPECT_GT(std::filesystem::file_size(tmp.path()), 30u << 20);
    writer.Close();
    EXPECT_EQ(writer.frames_written(), 700);
  }
  EXPECT_EQ(db.IntegrityCheck(), "ok");
  EXPECT_EQ(db.ReadFrames().size(), 700u);
}

TEST(DatabaseWriter, SequentialCommitsEveryBatchFrames) {
  Database db(":memory:", Database::Mode::kCreate);
  DatabaseWriterOptions options;
  options.batch_frames = 4;
  DatabaseWriter writer(&db, options, /*threaded=*/false);
  PushParents(&writer);
  for (frame_t i = 0; i < 10; ++i) writer.PushFrame(MakeFrameRecord(i, FrameStatus::kTracked));
  EXPECT_EQ(writer.commits(), 2);
  EXPECT_EQ(writer.frames_written(), 8);
  writer.Flush();
  EXPECT_EQ(writer.commits(), 3);
  EXPECT_EQ(writer.frames_written(), 10);
  EXPECT_EQ(db.ReadFrames().size(), 10u);
  writer.Close();
  EXPECT_THROW(writer.PushFrame(MakeFrameRecord(10, FrameStatus::kTracked)), CheckError);
}

TEST(DatabaseWriter, ThreadedCommitsOldBatchesWithoutFlush) {
  Database db(":memory:", Database::Mode::kCreate);
  DatabaseWriterOptions options;
  options.batch_frames = 1000;
  options.batch_ms = 20;
  DatabaseWriter writer(&db, options, /*threaded=*/true);
  PushParents(&writer);
  for (frame_t i = 0; i < 3; ++i) writer.PushFrame(MakeFrameRecord(i, FrameStatus::kTracked));
  // Only the age limit can commit these three frames.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (writer.frames_written() < 3 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(writer.frames_written(), 3);
  // One batch, or more when this thread was descheduled for over 20 ms.
  EXPECT_GE(writer.commits(), 1);
  writer.Close();
  EXPECT_GT(writer.busy_ms(), 0.0);
}

TEST(DatabaseWriter, FullQueueBlocksButLosesNothing) {
  Database db(":memory:", Database::Mode::kCreate);
  DatabaseWriterOptions options;
  options.max_queue_jobs = 1;
  options.batch_frames = 3;
  DatabaseWriter writer(&db, options, /*threaded=*/true);
  PushParents(&writer);
  for (frame_t i = 0; i < 100; ++i) writer.PushFrame(MakeFrameRecord(i, FrameStatus::kTracked, 8));
  writer.Close();
  EXPECT_EQ(writer.frames_written(), 100);
  EXPECT_EQ(db.ReadFrames().size(), 100u);
}

// A reader connection on the same file sees whole frames only: never a
// frames row without its frame_features and frame_point_matches rows.
TEST(DatabaseWriter, ReaderNeverSeesHalfAFrame) {
  TempPath tmp("reader");
  Database db(tmp.path(), Database::Mode::kCreate);
  constexpr int kFrames = 400;
  std::atomic<bool> done{false};
  std::atomic<int64_t> half_frames{0};
  std::atomic<int64_t> snapshots{0};
  std::atomic<int64_t> max_seen{0};
  std::string reader_error;
  std::thread reader([&] {
    try {
      Database r(tmp.path(), Database::Mode::kReadOnly);
      sqlite3_stmt* s = nullptr;
      sqlite3_prepare_v2(r.handle(),
                         "SELECT count(*), sum(ff.frame_id IS NULL OR pm.frame_id IS NULL) "
                         "FROM frames f LEFT JOIN frame_features ff USING (frame_id) "
                         "LEFT JOIN frame_point_matches pm USING (frame_id)",
                         -1, &s, nullptr);
      while (true) {
        const bool last = done.load();
        if (sqlite3_step(s) == SQLITE_ROW) {
          const int64_t count = sqlite3_column_int64(s, 0);
          half_frames += sqlite3_column_int64(s, 1);
          max_seen = std::max<int64_t>(max_seen, count);
          ++snapshots;
        }
        sqlite3_reset(s);
        // Also through the API, inside one read transaction.
        Database::Transaction t(&r);
        for (const FrameRow& row : r.ReadFrames()) {
          const std::optional<FrameRecord> record = r.ReadFrameRecord(row.frame_id);
          if (!record || static_cast<int>(record->keypoints.size()) != row.num_keypoints) {
            ++half_frames;
          }
        }
        t.Commit();
        if (last) break;
      }
      sqlite3_finalize(s);
    } catch (const std::exception& e) {
      reader_error = e.what();
    }
  });
  {
    DatabaseWriterOptions options;
    options.batch_frames = 7;
    options.batch_ms = 5;
    DatabaseWriter writer(&db, options, /*threaded=*/true);
    PushParents(&writer);
    for (frame_t i = 0; i < kFrames; ++i) {
      writer.PushFrame(MakeFrameRecord(i, FrameStatus::kTracked, 50));
      if (i % 50 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    writer.Close();
  }
  done = true;
  reader.join();
  EXPECT_EQ(reader_error, "");
  EXPECT_EQ(half_frames, 0);
  EXPECT_GE(snapshots, 1);
  EXPECT_EQ(max_seen, kFrames);
}

TEST(DatabaseWriter, ThreadedErrorReachesTheProducer) {
  TempPath tmp("error");
  {
    Database db(tmp.path(), Database::Mode::kCreate);
    DatabaseWriterOptions options;
    options.batch_frames = 100;
    DatabaseWriter writer(&db, options, /*threaded=*/true);
    PushParents(&writer);
    for (frame_t i = 0; i < 5; ++i) writer.PushFrame(MakeFrameRecord(i, FrameStatus::kTracked));
    // A job that writes a frame, then fails: its frame must not survive.
    writer.Push([](Database& db) {
      db.WriteFrame(MakeFrameRecord(5, FrameStatus::kTracked));
      throw std::runtime_error("disk on fire");
    });
    writer.PushFrame(MakeFrameRecord(6, FrameStatus::kTracked));
    try {
      writer.Flush();
      ADD_FAILURE() << "Flush did not rethrow";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "disk on fire");
    }
    // Sticky: every later call reports it too.
    EXPECT_THROW(writer.PushFrame(MakeFrameRecord(7, FrameStatus::kTracked)), std::runtime_error);
    EXPECT_THROW(writer.Close(), std::runtime_error);
  }
  Database db(tmp.path(), Database::Mode::kReadOnly);
  const std::vector<FrameRow> frames = db.ReadFrames();
  ASSERT_EQ(frames.size(), 5u);  // Everything before the failing job.
  EXPECT_EQ(frames.back().frame_id, 4);
  EXPECT_EQ(db.IntegrityCheck(), "ok");
}

// A failing job in the middle of a batch: the jobs before it in the batch
// (frames, a map point and its observation) are committed once each, the
// failing job's own rows are not.
TEST(DatabaseWriter, FailingJobKeepsTheJobsBeforeItInItsBatch) {
  TempPath tmp("replay");
  for (const bool threaded : {false, true}) {
    SCOPED_TRACE(threaded ? "threaded" : "sequential");
    {
      Database db(tmp.path(), Database::Mode::kCreate);
      DatabaseWriterOptions options;
      options.batch_frames = 4;
      options.batch_ms = 1e6;
      DatabaseWriter writer(&db, options, threaded);
      PushParents(&writer);
      for (frame_t i = 0; i < 6; ++i) writer.PushFrame(MakeFrameRecord(i, FrameStatus::kTracked));
      writer.Push([](Database& db) {
        MapPointRecord p;
        p.point_id = 7;
        p.map_id = 0;
        p.created_frame_id = 5;
        db.WriteMapPoint(p);
        db.WriteObservations({{7, 5, 1}});
      });
      auto failing = [&] {
        writer.Push([](Database& db) {
          db.WriteFrame(MakeFrameRecord(6, FrameStatus::kTracked));
          db.WriteObservations({{8, 6, 0}});  // No point 8: a foreign key error.
        });
      };
      if (threaded) {
        failing();
        EXPECT_THROW(writer.Flush(), CheckError);
      } else {
        EXPECT_THROW(failing(), CheckError);  // Sequential: at once.
      }
      EXPECT_THROW(writer.Close(), CheckError);
      // Frames 0-3 were committed before; 4, 5 and the point with the failure.
      EXPECT_EQ(writer.commits(), 2);
    }
    {
      Database db(tmp.path(), Database::Mode::kReadOnly);
      EXPECT_EQ(db.ReadFrames().size(), 6u);
      ASSERT_EQ(db.ReadMapPoints().size(), 1u);
      ASSERT_EQ(db.ReadObservations().size(), 1u);
      EXPECT_EQ(db.ReadObservations()[0].point_id, 7);
      EXPECT_EQ(db.ReadEvents().size(), 1u);  // PushParents' event, not twice.
      EXPECT_EQ(db.IntegrityCheck(), "ok");
    }
    std::remove(tmp.path().c_str());
  }
}

TEST(DatabaseWriter, SequentialErrorIsThrownAtOnce) {
  Database db(":memory:", Database::Mode::kCreate);
  DatabaseWriter writer(&db, DatabaseWriterOptions(), /*threaded=*/false);
  PushParents(&writer);
  writer.PushFrame(MakeFrameRecord(0, FrameStatus::kTracked));
  // A duplicate frame id violates the primary key: a CheckError naming the db.
  try {
    writer.PushFrame(MakeFrameRecord(0, FrameStatus::kTracked));
    ADD_FAILURE() << "no error";
  } catch (const CheckError& e) {
    EXPECT_THAT(e.what(), HasSubstr(":memory:"));
    EXPECT_THAT(e.what(), HasSubstr("UNIQUE"));
  }
  EXPECT_THROW(writer.Flush(), CheckError);
  EXPECT_EQ(db.ReadFrames().size(), 1u);
}

TEST(DatabaseWriter, RejectsReadOnlyDatabasesAndBadOptions) {
  TempPath tmp("ro");
  { Database db(tmp.path(), Database::Mode::kCreate); }
  Database ro(tmp.path(), Database::Mode::kReadOnly);
  EXPECT_THROW(DatabaseWriter(&ro, DatabaseWriterOptions(), true), CheckError);
  Database db(":memory:", Database::Mode::kCreate);
  DatabaseWriterOptions bad;
  bad.batch_frames = 0;
  EXPECT_FALSE(bad.Check());
  EXPECT_THROW(DatabaseWriter(&db, bad, false), CheckError);
}

}  // namespace
}  // namespace slamdb
