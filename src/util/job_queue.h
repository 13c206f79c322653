// A bounded, blocking multi-producer multi-consumer queue (after COLMAP's
// util/threading.h JobQueue). Push blocks while the queue is full; Pop blocks
// while it is empty. Stop() wakes every waiter: Push then returns false and Pop
// drains what is left, then returns std::nullopt.
//
// Thread safety: all members may be called from any thread.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <mutex>
#include <optional>

#include "util/check.h"

namespace slamdb {

template <typename T>
class JobQueue {
 public:
  explicit JobQueue(size_t max_size) : max_size_(max_size) {
    THROW_CHECK_GT(max_size, 0u);
  }

  // Blocks while full. Returns false (and drops the job) once stopped.
  bool Push(T job) {
    std::unique_lock<std::mutex> lock(mutex_);
    not_full_.wait(lock, [&] { return stopped_ || jobs_.size() < max_size_; });
    if (stopped_) return false;
    jobs_.push_back(std::move(job));
    not_empty_.notify_one();
    return true;
  }

  // Blocks while empty and not stopped. Returns nullopt when stopped and empty.
  std::optional<T> Pop() {
    std::unique_lock<std::mutex> lock(mutex_);
    not_empty_.wait(lock, [&] { return stopped_ || !jobs_.empty(); });
    return PopLocked();
  }

  // Like Pop, but gives up after `timeout` and returns nullopt.
  template <typename Rep, typename Period>
  std::optional<T> PopFor(std::chrono::duration<Rep, Period> timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    not_empty_.wait_for(lock, timeout,
                        [&] { return stopped_ || !jobs_.empty(); });
    return PopLocked();
  }

  // Blocks until every pushed job has been popped.
  void WaitUntilEmpty() {
    std::unique_lock<std::mutex> lock(mutex_);
    empty_.wait(lock, [&] { return jobs_.empty(); });
  }

  void Stop() {
    std::lock_guard<std::mutex> lock(mutex_);
    stopped_ = true;
    not_full_.notify_all();
    not_empty_.notify_all();
  }

  size_t Size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return jobs_.size();
  }
  size_t MaxSize() const { return max_size_; }

 private:
  std::optional<T> PopLocked() {
    if (jobs_.empty()) return std::nullopt;
    T job = std::move(jobs_.front());
    jobs_.pop_front();
    not_full_.notify_one();
    if (jobs_.empty()) empty_.notify_all();
    return job;
  }

  const size_t max_size_;

  // Guarded by mutex_.
  mutable std::mutex mutex_;
  std::condition_variable not_full_;
  std::condition_variable not_empty_;
  std::condition_variable empty_;
  std::deque<T> jobs_;   // GUARDED_BY(mutex_)
  bool stopped_ = false;  // GUARDED_BY(mutex_)
};

}  // namespace slamdb
