// Writes to the database off the SLAM thread. Producers Push() write jobs
// into a bounded queue; one writer thread applies them in order and commits
// in small batches (every `batch_frames` frames or `batch_ms` milliseconds,
// whichever comes first), so a frame's row, features and matches always land
// in the same transaction and a reader never sees half a frame.
//
// Sequential mode (threaded = false) applies each job on the caller's thread
// with the same batching, deterministically.
//
// Errors: a job that throws stops the writer; the exception is rethrown to
// the producer on its next Push(), Flush() or Close().
//
// Thread safety: Push/Flush/Close may be called from any thread.
#pragma once

#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>

#include "db/database.h"
#include "util/job_queue.h"

namespace slamdb {

struct DatabaseWriterOptions {
  int max_queue_jobs = 256;  // Push blocks when this many jobs are waiting.
  int batch_frames = 10;     // Commit after this many frame jobs ...
  double batch_ms = 200;     // ... or when the open batch is this old.
  bool Check() const {
    return max_queue_jobs > 0 && batch_frames > 0 && batch_ms > 0;
  }
};

class DatabaseWriter {
 public:
  using Job = std::function<void(Database&)>;

  // `db` must outlive the writer and not be used by others meanwhile.
  DatabaseWriter(Database* db, const DatabaseWriterOptions& options,
                 bool threaded);
  // Commits what is pending and joins the thread (errors are swallowed here;
  // call Close() to see them).
  ~DatabaseWriter();

  // A frame job counts toward batch_frames; other jobs (map points, events)
  // ride in the current batch.
  void PushFrame(FrameRecord record);
  void Push(Job job);
  // Blocks until every job pushed so far is committed.
  void Flush();
  // Flush, then stop the thread. Further pushes are errors.
  void Close();

  // Counters for benchmarks.
  int64_t frames_written() const;
  int64_t commits() const;

 private:
  // ... implementation-defined members (thread, queue, batch state, error).
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace slamdb
