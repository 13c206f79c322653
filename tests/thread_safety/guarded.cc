// Compiled by the thread_safety_* tests with clang -Wthread-safety -Werror:
// this file must compile, and with -DUNGUARDED (a guarded member read
// without its mutex) or -DWAIT_UNLOCKED (a wait without the mutex) it must
// not, which shows that util/mutex.h's annotations reach the analysis.
#include "util/mutex.h"

namespace slamdb {

class Counter {
 public:
  void Add() {
    MutexLock lock(&mutex_);
    ++count_;
    cv_.SignalAll();
  }
  void WaitForOne() {
    MutexLock lock(&mutex_);
    while (count_ == 0) cv_.Wait(&mutex_);
  }
  int Peek() const REQUIRES(mutex_) { return count_; }
#ifdef UNGUARDED
  int Unlocked() const { return count_; }
#endif
#ifdef WAIT_UNLOCKED
  void WaitWithoutTheLock() { cv_.Wait(&mutex_); }
#endif

 private:
  mutable Mutex mutex_;
  CondVar cv_;
  int count_ GUARDED_BY(mutex_) = 0;
};

}  // namespace slamdb

int main() {
  slamdb::Counter c;
  c.Add();
  c.WaitForOne();
  return 0;
}
