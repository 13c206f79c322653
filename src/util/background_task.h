// One task at a time in a thread of its own, whose result the owner picks
// up when it is ready: Start(task) runs `task(stop)` in a new thread, first
// stopping and dropping the one before (the newest task makes it stale);
// Take(wait) returns the result once. The task sees `stop` become true when
// it is cancelled and should return soon; the owner waits for it to return.
// An exception the task throws is rethrown by Take.
//
// Thread safety: the methods from one thread at a time (the owner's); the
// task runs in its own thread.
#pragma once

#include <atomic>
#include <exception>
#include <functional>
#include <optional>
#include <thread>
#include <utility>

#include "util/mutex.h"

namespace slamdb {

template <typename Result>
class BackgroundTask {
 public:
  using Task = std::function<Result(const std::atomic<bool>& stop)>;

  BackgroundTask() = default;
  // Stops a running task and joins.
  ~BackgroundTask() { Cancel(); }
  BackgroundTask(const BackgroundTask&) = delete;
  BackgroundTask& operator=(const BackgroundTask&) = delete;

  // Stops and drops the task before (waiting until it returns), then runs
  // `task` in a new thread.
  void Start(Task task) {
    Cancel();
    thread_ = std::thread([this, task = std::move(task)] {
      std::optional<Result> result;
      std::exception_ptr error;
      try {
        result.emplace(task(stop_));
      } catch (...) {
        error = std::current_exception();
      }
      MutexLock lock(&mutex_);
      result_ = std::move(result);
      error_ = error;
      done_ = true;
    });
  }

  // Stops a running task (waiting until it returns) and drops its result, or
  // a finished one's.
  void Cancel() {
    stop_.store(true, std::memory_order_relaxed);
    if (thread_.joinable()) thread_.join();
    stop_.store(false, std::memory_order_relaxed);
    MutexLock lock(&mutex_);
    done_ = false;
    result_.reset();
    error_ = nullptr;
  }

  // Whether a task was started and its result not yet taken or dropped.
  bool Pending() const { return thread_.joinable(); }

  // The result of the task once it has returned (once); with `wait`, blocks
  // until it has. Nothing when no task is pending, or (without wait) while
  // it still runs. Rethrows what the task threw.
  std::optional<Result> Take(bool wait) {
    if (!thread_.joinable()) return std::nullopt;
    if (!wait) {
      MutexLock lock(&mutex_);
      if (!done_) return std::nullopt;
    }
    thread_.join();
    MutexLock lock(&mutex_);
    std::optional<Result> result = std::move(result_);
    result_.reset();
    done_ = false;
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
    return result;
  }

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;  // The owner's; joinable while a task is pending.

  // Guarded by mutex_: what the task's thread hands over.
  Mutex mutex_;
  bool done_ GUARDED_BY(mutex_) = false;
  std::optional<Result> result_ GUARDED_BY(mutex_);
  std::exception_ptr error_ GUARDED_BY(mutex_);
};

}  // namespace slamdb
