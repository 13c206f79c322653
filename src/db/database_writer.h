// Writes to the database off the SLAM thread. Producers Push() write jobs
// into a bounded queue; one writer thread applies them in order and commits
// in small batches (every `batch_frames` frames or `batch_ms` milliseconds,
// whichever comes first), so a frame's row, features and matches always land
// in the same transaction and a reader never sees half a frame. Producers
// wait when the queue is full, in Flush/Close, and in PushFrame while
// batch_frames frames are pushed but not yet committed: a crash (SIGKILL,
// power loss with synchronous=NORMAL aside) loses at most the last
// batch_frames frames, and none committed more than batch_ms before it
// unless the writer was busy with one job for longer.
//
// Threaded mode on a file: WAL checkpoints run on a second thread with its
// own connection (PASSIVE, every Database::kWalCheckpointPages WAL pages),
// not inside the writer's commits; Close joins it and gives the connection
// its own checkpoints back.
//
// Sequential mode (threaded = false) applies each job on the caller's thread
// with the same batching by frames; the age limit is not used, so commit
// boundaries (and commits()) are deterministic.
//
// Errors: a job that throws stops the writer. Its own changes are rolled back
// (with the batch; the jobs before it in the batch then run again in a new
// transaction), every job before it is committed, the jobs after it are
// dropped. The exception is rethrown to the producer on its next
// PushFrame(), Push(), Flush() or Close() (sequential mode: at once), and on
// every call after that.
//
// Jobs must not open a Database::Transaction: they run inside the batch's.
// A job may run twice (see Errors): it must only write what it captured.
//
// Thread safety: PushFrame/Push/Flush/Close and the counters may be called
// from any thread.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>

#include "db/database.h"
#include "scene/map_proposal.h"

namespace slamdb {

struct DatabaseWriterOptions {
  int max_queue_jobs = 256;  // Push blocks when this many jobs are waiting.
  int batch_frames = 10;     // Commit after this many frame jobs ...
  double batch_ms = 200;     // ... or when the open batch is this old.
  // A map point moved by bundle adjustment, and by no more than this (map
  // units; the first map has median depth 1) from the position last written,
  // is written later (PointMoveFilter); 0 writes every move.
  double point_move_threshold = 0.01;
  bool Check() const {
    return max_queue_jobs > 0 && batch_frames > 0 && batch_ms > 0 &&
           point_move_threshold >= 0;
  }
};

class DatabaseWriter {
 public:
  using Job = std::function<void(Database&)>;

  // `db` must be writable, outlive the writer and not be used by others
  // meanwhile (the writer thread owns it until Close()).
  DatabaseWriter(Database* db, const DatabaseWriterOptions& options,
                 bool threaded);
  // Commits what is pending and joins the thread (errors are swallowed here;
  // call Close() to see them).
  ~DatabaseWriter();
  DatabaseWriter(const DatabaseWriter&) = delete;
  DatabaseWriter& operator=(const DatabaseWriter&) = delete;

  // A frame job counts toward batch_frames; other jobs (map points, events)
  // ride in the current batch.
  void PushFrame(FrameRecord record);
  void Push(Job job);
  // A change of local mapping. The deltas of a batch are folded into one
  // (MapDeltaBatch: a point moved by several bundle adjustments is written
  // once) and written before the next job that is not a frame, or before the
  // batch commits. Small moves of points are deferred (PointMoveFilter,
  // options.point_move_threshold): a commit leaves every point within the
  // threshold of its latest position, and the deferred positions are written
  // before every job that is not a frame or a delta, and by Flush and Close;
  // from then on the committed tables are those of writing each delta in
  // turn. An empty delta is dropped.
  void PushMapDelta(MapDelta delta);
  // Blocks until every job pushed so far is committed (deferred point
  // positions too).
  void Flush();
  // Flush, then stop the thread. Further pushes are errors (CheckError).
  void Close();

  // Counters for benchmarks: frames committed, transactions committed, and the
  // time the writer spent applying jobs and committing (milliseconds; wall
  // time, and the applying thread's CPU time in it).
  int64_t frames_written() const;
  int64_t commits() const;
  double busy_ms() const;
  double busy_cpu_ms() const;
  // Threaded mode: the WAL checkpoints of the checkpoint thread, and their
  // wall time (not in busy_ms).
  int64_t checkpoints() const;
  double checkpoint_ms() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace slamdb
