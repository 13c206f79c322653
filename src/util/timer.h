// Wall-clock stopwatch for per-stage timings (milliseconds), and the CPU
// time of the calling thread.
#pragma once

#include <time.h>

#include <chrono>

namespace slamdb {

class Timer {
 public:
  Timer() : start_(Clock::now()) {}
  void Restart() { start_ = Clock::now(); }
  double ElapsedMs() const {
    return std::chrono::duration<double, std::milli>(Clock::now() - start_)
        .count();
  }
  double ElapsedSeconds() const { return ElapsedMs() * 1e-3; }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point start_;
};

// CPU time of the calling thread (ms since it started): unlike wall time, it
// leaves out the time the thread waited for a core, a lock or the disk.
inline double ThreadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

}  // namespace slamdb
