// A bounded, blocking multi-producer multi-consumer queue (after COLMAP's
// util/threading.h JobQueue). Push blocks while the queue is full; Pop blocks
// while it is empty. Stop() wakes every waiter: Push then returns false and Pop
// drains what is left, then returns std::nullopt.
//
// Thread safety: all members may be called from any thread.
#pragma once

#include <chrono>
#include <cstddef>
#include <deque>
#include <optional>

#include "util/check.h"
#include "util/mutex.h"

namespace slamdb {

template <typename T>
class JobQueue {
 public:
  explicit JobQueue(size_t max_size) : max_size_(max_size) {
    THROW_CHECK_GT(max_size, 0u);
  }

  // Blocks while full. Returns false (and drops the job) once stopped.
  bool Push(T job) EXCLUDES(mutex_) {
    MutexLock lock(&mutex_);
    while (!(stopped_ || jobs_.size() < max_size_)) not_full_.Wait(&mutex_);
    if (stopped_) return false;
    jobs_.push_back(std::move(job));
    not_empty_.Signal();
    return true;
  }

  // Blocks while empty and not stopped. Returns nullopt when stopped and empty.
  std::optional<T> Pop() EXCLUDES(mutex_) {
    MutexLock lock(&mutex_);
    while (!(stopped_ || !jobs_.empty())) not_empty_.Wait(&mutex_);
    return PopLocked();
  }

  // Like Pop, but gives up after `timeout` and returns nullopt.
  template <typename Rep, typename Period>
  std::optional<T> PopFor(std::chrono::duration<Rep, Period> timeout) EXCLUDES(mutex_) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    MutexLock lock(&mutex_);
    while (!(stopped_ || !jobs_.empty())) {
      const auto now = std::chrono::steady_clock::now();
      if (now >= deadline) break;
      not_empty_.WaitFor(&mutex_, deadline - now);
    }
    return PopLocked();
  }

  // Blocks until every pushed job has been popped.
  void WaitUntilEmpty() EXCLUDES(mutex_) {
    MutexLock lock(&mutex_);
    while (!jobs_.empty()) empty_.Wait(&mutex_);
  }

  void Stop() EXCLUDES(mutex_) {
    MutexLock lock(&mutex_);
    stopped_ = true;
    not_full_.SignalAll();
    not_empty_.SignalAll();
  }

  size_t Size() const EXCLUDES(mutex_) {
    MutexLock lock(&mutex_);
    return jobs_.size();
  }
  size_t MaxSize() const { return max_size_; }

 private:
  std::optional<T> PopLocked() REQUIRES(mutex_) {
    if (jobs_.empty()) return std::nullopt;
    T job = std::move(jobs_.front());
    jobs_.pop_front();
    not_full_.Signal();
    if (jobs_.empty()) empty_.SignalAll();
    return job;
  }

  const size_t max_size_;

  mutable Mutex mutex_;
  CondVar not_full_;
  CondVar not_empty_;
  CondVar empty_;
  std::deque<T> jobs_ GUARDED_BY(mutex_);
  bool stopped_ GUARDED_BY(mutex_) = false;
};

}  // namespace slamdb
