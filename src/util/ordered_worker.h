// A thread that runs jobs in the order they were sent and tells the senders
// when theirs is done: Send() returns a ticket, WaitFor(ticket) blocks until
// that job has run. A job may mark itself published part-way
// (MarkPublished, from inside the run), which WaitForPublished accepts too:
// local mapping publishes a keyframe's new points before its bundle
// adjustment, and the next frame needs only those.
//
// The first exception a job throws stops the worker: later Sends throw it,
// and so do the waits; the jobs still queued are not run.
//
// Thread safety: Send, the waits, Idle and RethrowError from any thread;
// MarkPublished from the job being run.
#pragma once

#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <thread>
#include <utility>

#include "util/job_queue.h"
#include "util/mutex.h"

namespace slamdb {

template <typename Job>
class OrderedWorker {
 public:
  OrderedWorker(size_t capacity, std::function<void(Job)> run)
      : run_(std::move(run)), jobs_(capacity), thread_([this] { Loop(); }) {}

  // Runs what is queued, then joins.
  ~OrderedWorker() {
    jobs_.Stop();
    thread_.join();
  }

  OrderedWorker(const OrderedWorker&) = delete;
  OrderedWorker& operator=(const OrderedWorker&) = delete;

  // Queues `job` (blocking while the queue is full) and returns its ticket,
  // 1, 2, ... in queue order also with several senders.
  int64_t Send(Job job) EXCLUDES(mutex_) {
    MutexLock send_lock(&send_mutex_);
    int64_t ticket = 0;
    {
      MutexLock lock(&mutex_);
      if (error_) std::rethrow_exception(error_);
      ticket = ++sent_;
    }
    if (!jobs_.Push(std::move(job))) RethrowError();
    return ticket;
  }

  // Blocks until the job of `ticket` has run.
  void WaitFor(int64_t ticket) EXCLUDES(mutex_) {
    MutexLock lock(&mutex_);
    while (!(done_ >= ticket || error_)) cv_.Wait(&mutex_);
    if (error_) std::rethrow_exception(error_);
  }
  // Blocks until the job of `ticket` has run or marked itself published.
  void WaitForPublished(int64_t ticket) EXCLUDES(mutex_) {
    MutexLock lock(&mutex_);
    while (!(done_ >= ticket || published_ >= ticket || error_)) cv_.Wait(&mutex_);
    if (error_) std::rethrow_exception(error_);
  }
  // Blocks until every job sent so far has run.
  void WaitForAll() EXCLUDES(mutex_) {
    MutexLock lock(&mutex_);
    while (!(done_ >= sent_ || error_)) cv_.Wait(&mutex_);
    if (error_) std::rethrow_exception(error_);
  }
  bool Idle() const EXCLUDES(mutex_) {
    MutexLock lock(&mutex_);
    return done_ >= sent_;
  }

  // From inside the job being run.
  void MarkPublished() EXCLUDES(mutex_) {
    MutexLock lock(&mutex_);
    published_ = done_ + 1;
    cv_.SignalAll();
  }

  void RethrowError() const EXCLUDES(mutex_) {
    MutexLock lock(&mutex_);
    if (error_) std::rethrow_exception(error_);
  }

 private:
  bool Failed() const EXCLUDES(mutex_) {
    MutexLock lock(&mutex_);
    return error_ != nullptr;
  }

  void Loop() {
    while (std::optional<Job> job = jobs_.Pop()) {
      std::exception_ptr error;
      if (!Failed()) {
        try {
          run_(std::move(*job));
        } catch (...) {
          error = std::current_exception();
        }
      }
      MutexLock lock(&mutex_);
      if (error && !error_) {
        error_ = error;
        jobs_.Stop();
      }
      ++done_;
      cv_.SignalAll();
    }
  }

  const std::function<void(Job)> run_;
  // Keeps ticket order and queue order the same with several senders.
  Mutex send_mutex_ ACQUIRED_BEFORE(mutex_);
  mutable Mutex mutex_;
  CondVar cv_;
  int64_t sent_ GUARDED_BY(mutex_) = 0;
  int64_t done_ GUARDED_BY(mutex_) = 0;
  int64_t published_ GUARDED_BY(mutex_) = 0;
  std::exception_ptr error_ GUARDED_BY(mutex_);
  JobQueue<Job> jobs_;
  std::thread thread_;              // Last: starts once the rest is built.
};

}  // namespace slamdb
