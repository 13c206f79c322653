#include "db/database_writer.h"

#include <atomic>
#include <chrono>
#include <exception>
#include <future>

#include <optional>
#include <thread>
#include <vector>

#include "db/map_delta_batch.h"
#include "db/point_move_filter.h"
#include "db/sqlite_util.h"
#include "util/check.h"
#include "util/job_queue.h"
#include "util/mutex.h"
#include "util/timer.h"

namespace slamdb {

struct DatabaseWriter::Impl {
  // A queued job, a map delta (delta set, job empty) or a flush marker
  // (flushed set, job empty).
  struct Item {
    Job job;
    std::optional<MapDelta> delta;
    bool is_frame = false;
    std::shared_ptr<std::promise<void>> flushed;
  };

  Impl(Database* database, const DatabaseWriterOptions& writer_options,
       bool is_threaded)
      : db(database),
        options(writer_options),
        threaded(is_threaded),
        queue(static_cast<size_t>(writer_options.max_queue_jobs)),
        point_filter(writer_options.point_move_threshold) {}

  // The writer thread: applies jobs in order, commits full or old batches.
  void Run() {
    while (true) {
      std::optional<Item> item;
      if (batch && !failed) {
        const double remaining_ms = options.batch_ms - batch_age.ElapsedMs();
        if (remaining_ms <= 0) {
          TimedCommit();
          continue;
        }
        item = queue.PopFor(std::chrono::duration<double, std::milli>(remaining_ms));
        if (!item) {  // The batch is old enough (or the queue was stopped).
          TimedCommit();
          continue;
        }
      } else {
        item = queue.Pop();
        if (!item) break;  // Stopped and drained.
      }
      Apply(&*item);
    }
    if (batch) TimedCommit();
  }

  // Applies one item on the applying thread (the writer thread, or the
  // caller under apply_mutex in sequential mode). Never throws: errors are
  // recorded by Fail().
  void Apply(Item* item) {
    if (failed) {  // Draining after an error: only release flush waiters.
      if (item->flushed) item->flushed->set_value();
      return;
    }
    Timer timer;
    const double cpu_start_ms = ThreadCpuMs();
    try {
      if (item->flushed) {
        WritePendingDeltas();  // Only in an open batch: deltas open one.
        if (point_filter.has_deferred()) {
          OpenBatch();
          WriteDeferredPoints();
        }
        CommitBatch();
      } else {
        OpenBatch();
        if (item->delta) {
          pending_deltas.Add(*item->delta);
        } else {
          // Frame rows commute with the pending deltas (they name frames
          // written before them); every other job sees them written, with
          // the deferred point positions (a merge moves the points).
          if (!item->is_frame) {
            WritePendingDeltas();
            WriteDeferredPoints();
          }
          RunJob(std::move(item->job));
        }
        if (item->is_frame) ++batch_frames;
        if (batch_frames >= options.batch_frames) CommitBatch();
      }
    } catch (...) {
      Fail(std::current_exception());
    }
    AddBusy(timer.ElapsedMs(), ThreadCpuMs() - cpu_start_ms);
    if (item->flushed) item->flushed->set_value();
  }

  // Runs a job in the open batch. A job that throws leaves nothing behind
  // while the jobs before it in the batch are still committed: the batch is
  // rolled back and those jobs run again in a new one, which is committed.
  // (A savepoint per job did the same at a cost that grew with the job: with
  // foreign keys on, every INSERT releases a statement journal, and SQLite
  // truncates the in-memory journal by walking the savepoint's whole chunk
  // list; the savepoint kept it as long as the job's pages.)
  void RunJob(Job job) {
    try {
      job(*db);
    } catch (...) {
      try {
        ReplayBatch();
      } catch (...) {
        // The job's error is the one to report; Fail() rolls back the batch.
      }
      throw;
    }
    batch_jobs.push_back(std::move(job));
  }

  void OpenBatch() {
    if (batch) return;
    batch.emplace(db);
    batch_frames = 0;
    batch_age.Restart();
  }

  // The map deltas folded so far, without the point moves the filter
  // defers, written as one job. (The filter decides here, once: the job
  // captures what it writes, so a replay writes the same.)
  void WritePendingDeltas() {
    if (pending_deltas.empty()) return;
    auto folded = std::make_shared<MapDeltaBatch>(std::move(pending_deltas));
    pending_deltas = MapDeltaBatch();
    folded->DeferPointMoves(&point_filter);
    std::shared_ptr<const MapDeltaBatch> job_batch = std::move(folded);
    RunJob([job_batch](Database& db) { job_batch->Write(&db); });
  }

  // The deferred point positions, written as one job.
  void WriteDeferredPoints() {
    if (!point_filter.has_deferred()) return;
    auto points = std::make_shared<const std::vector<MapPointRecord>>(point_filter.TakeDeferred());
    RunJob([points](Database& db) { db.WriteMapPoints(*points); });
  }

  // Rolls back the open batch and commits the jobs it had applied again.
  void ReplayBatch() {
    batch.reset();
    batch.emplace(db);
    for (const Job& job : batch_jobs) job(*db);
    CommitBatch();
  }

  void CommitBatch() {
    if (!batch) return;
    WritePendingDeltas();
    batch->Commit();
    batch.reset();
    batch_jobs.clear();
    commits.fetch_add(1);
    {
      MutexLock lock(&committed_mutex);
      frames_written.fetch_add(batch_frames);
    }
    committed_cv.SignalAll();
    batch_frames = 0;
  }

  // Threaded mode, file database: WAL checkpoints run on a thread of their
  // own with their own connection, so the writer's commits only append to
  // the WAL (a checkpoint at commit cost the writer a copy of 10,000 pages
  // and two fsyncs every ~180 frames: vamr_desk 0.6 of its 1.0 ms/frame in
  // COMMIT). PASSIVE checkpoints never block the writer; the next
  // transaction after a complete one restarts the WAL.
  void StartCheckpoints() {
    if (db->path() == ":memory:") return;
    checkpoint_db = std::make_unique<Database>(db->path(), Database::Mode::kReadWrite);
    db->SetWalCommitHook([this](int pages) {
      if (pages < Database::kWalCheckpointPages) return;
      MutexLock lock(&checkpoint_mutex);
      checkpoint_wanted = true;
      checkpoint_cv.Signal();
    });
    checkpoint_thread = std::thread([this] { RunCheckpoints(); });
  }

  void RunCheckpoints() {
    while (true) {
      {
        MutexLock lock(&checkpoint_mutex);
        while (!checkpoint_wanted && !checkpoint_stop) checkpoint_cv.Wait(&checkpoint_mutex);
        if (checkpoint_stop) return;
        checkpoint_wanted = false;
      }
      Timer timer;
      try {
        checkpoint_db->CheckpointPassive();
      } catch (...) {
        MutexLock lock(&checkpoint_mutex);
        checkpoint_error = std::current_exception();
        return;
      }
      checkpoints.fetch_add(1);
      checkpoint_ms.store(checkpoint_ms.load() + timer.ElapsedMs());
    }
  }

  // After the writer thread ended: joins the checkpoint thread, closes its
  // connection and gives the writer's connection its checkpoints back.
  // Throws the checkpoint thread's error, if any.
  void StopCheckpoints() {
    if (!checkpoint_thread.joinable()) return;
    {
      MutexLock lock(&checkpoint_mutex);
      checkpoint_stop = true;
      checkpoint_cv.Signal();
    }
    checkpoint_thread.join();
    checkpoint_db.reset();
    db->SetWalCommitHook(nullptr);
    MutexLock lock(&checkpoint_mutex);
    if (checkpoint_error) std::rethrow_exception(checkpoint_error);
  }

  // Threaded mode: a new frame waits while batch_frames frames are pushed
  // but not committed, so a crash loses at most that many.
  void WaitForRoom() {
    MutexLock lock(&committed_mutex);
    while (!(frames_pushed - frames_written.load() < options.batch_frames || failed)) {
      committed_cv.Wait(&committed_mutex);
    }
    ++frames_pushed;
  }

  void TimedCommit() {
    Timer timer;
    const double cpu_start_ms = ThreadCpuMs();
    try {
      CommitBatch();
    } catch (...) {
      Fail(std::current_exception());
    }
    AddBusy(timer.ElapsedMs(), ThreadCpuMs() - cpu_start_ms);
  }

  void Fail(std::exception_ptr e) {
    batch.reset();  // Rolls back whatever is still open.
    batch_jobs.clear();
    pending_deltas = MapDeltaBatch();
    {
      MutexLock lock(&error_mutex);
      if (!error) error = e;
    }
    {
      MutexLock lock(&committed_mutex);
      failed = true;
    }
    committed_cv.SignalAll();
    queue.Stop();  // Wakes blocked producers; what is queued gets drained.
  }

  void AddBusy(double ms, double cpu_ms) {
    // Only the applying thread writes; readers may load at any time.
    busy_ms.store(busy_ms.load() + ms);
    busy_cpu_ms.store(busy_cpu_ms.load() + cpu_ms);
  }

  void ThrowIfFailed() const {
    if (!failed) return;
    MutexLock lock(&error_mutex);
    std::rethrow_exception(error);
  }

  void Enqueue(Item item) {
    THROW_CHECK_MSG(!closed, "DatabaseWriter used after Close()");
    ThrowIfFailed();
    if (threaded) {
      if (!queue.Push(std::move(item))) {
        ThrowIfFailed();
        THROW_CHECK_MSG(false, "DatabaseWriter used after Close()");
      }
    } else {
      MutexLock lock(&apply_mutex);
      Apply(&item);
      ThrowIfFailed();
    }
  }

  void Flush() {
    ThrowIfFailed();
    Item marker;
    marker.flushed = std::make_shared<std::promise<void>>();
    std::future<void> done = marker.flushed->get_future();
    if (threaded) {
      if (queue.Push(std::move(marker))) done.wait();
    } else {
      MutexLock lock(&apply_mutex);
      Apply(&marker);
    }
    ThrowIfFailed();
  }

  void Close() {
    if (closed.exchange(true)) {
      ThrowIfFailed();
      return;
    }
    std::exception_ptr flush_error;
    try {
      Flush();
    } catch (...) {
      flush_error = std::current_exception();
    }
    if (threaded) {
      queue.Stop();
      if (thread.joinable()) thread.join();
    }
    try {
      StopCheckpoints();
    } catch (...) {
      if (!flush_error) flush_error = std::current_exception();
    }
    if (flush_error) std::rethrow_exception(flush_error);
    ThrowIfFailed();
  }

  Database* const db;
  const DatabaseWriterOptions options;
  const bool threaded;
  JobQueue<Item> queue;
  std::thread thread;

  // Used only by the applying thread.
  std::optional<Database::Transaction> batch;  // The open batch, if any.
  std::vector<Job> batch_jobs;                  // The jobs applied in it.
  MapDeltaBatch pending_deltas;                 // Its deltas not yet written.
  PointMoveFilter point_filter;                 // Point moves written later.
  int batch_frames = 0;                         // Frame jobs in it.
  Timer batch_age;                              // Since it was opened.

  // Serializes callers in sequential mode.
  Mutex apply_mutex;

  // The first error; set once, before `failed`.
  mutable Mutex error_mutex;
  std::exception_ptr error GUARDED_BY(error_mutex);
  std::atomic<bool> failed{false};
  std::atomic<bool> closed{false};

  std::atomic<int64_t> frames_written{0};  // Written under committed_mutex.
  Mutex committed_mutex;
  CondVar committed_cv;
  int64_t frames_pushed GUARDED_BY(committed_mutex) = 0;  // Threaded mode.
  std::atomic<int64_t> commits{0};
  std::atomic<double> busy_ms{0};
  std::atomic<double> busy_cpu_ms{0};

  // The checkpoint thread (threaded mode) and its connection.
  std::unique_ptr<Database> checkpoint_db;
  std::thread checkpoint_thread;
  Mutex checkpoint_mutex;
  CondVar checkpoint_cv;
  bool checkpoint_wanted GUARDED_BY(checkpoint_mutex) = false;
  bool checkpoint_stop GUARDED_BY(checkpoint_mutex) = false;
  std::exception_ptr checkpoint_error GUARDED_BY(checkpoint_mutex);
  std::atomic<int64_t> checkpoints{0};
  std::atomic<double> checkpoint_ms{0};  // Written by the checkpoint thread.
};

DatabaseWriter::DatabaseWriter(Database* db, const DatabaseWriterOptions& options,
                               bool threaded) {
  THROW_CHECK(db != nullptr);
  THROW_CHECK(options.Check());
  THROW_CHECK_MSG(sqlite3_db_readonly(db->handle(), "main") == 0,
                  db->path() << " is read-only");
  impl_ = std::make_unique<Impl>(db, options, threaded);
  if (threaded) {
    impl_->StartCheckpoints();
    impl_->thread = std::thread([this] { impl_->Run(); });
  }
}

DatabaseWriter::~DatabaseWriter() {
  try {
    impl_->Close();
  } catch (...) {
    // Documented: errors surface through Close() only.
  }
}

void DatabaseWriter::PushFrame(FrameRecord record) {
  if (impl_->threaded) impl_->WaitForRoom();
  Impl::Item item;
  item.is_frame = true;
  item.job = [record = std::move(record)](Database& db) { db.WriteFrame(record); };
  impl_->Enqueue(std::move(item));
}

void DatabaseWriter::PushMapDelta(MapDelta delta) {
  if (delta.empty()) return;
  Impl::Item item;
  item.delta.emplace(std::move(delta));
  impl_->Enqueue(std::move(item));
}

void DatabaseWriter::Push(Job job) {
  THROW_CHECK(job != nullptr);
  Impl::Item item;
  item.job = std::move(job);
  impl_->Enqueue(std::move(item));
}

void DatabaseWriter::Flush() { impl_->Flush(); }

void DatabaseWriter::Close() { impl_->Close(); }

int64_t DatabaseWriter::frames_written() const { return impl_->frames_written.load(); }

int64_t DatabaseWriter::commits() const { return impl_->commits.load(); }

double DatabaseWriter::busy_ms() const { return impl_->busy_ms.load(); }

double DatabaseWriter::busy_cpu_ms() const { return impl_->busy_cpu_ms.load(); }

int64_t DatabaseWriter::checkpoints() const { return impl_->checkpoints.load(); }

double DatabaseWriter::checkpoint_ms() const { return impl_->checkpoint_ms.load(); }

}  // namespace slamdb
