#include "app/recovery_scheduler.h"

namespace slamdb {

RecoveryScheduler::RecoveryScheduler(int keyframes_per_frame)
    : keyframes_per_frame_(keyframes_per_frame) {}

void RecoveryScheduler::TriggerSent() {
  MutexLock lock(&mutex_);
  ++triggers_sent_;
}

void RecoveryScheduler::CloseKeyframeWindow() {
  if (!bounded()) return;
  MutexLock lock(&mutex_);
  while (!((allowance_waiters_ == 0 || allowance_ == 0) && keyframes_in_flight_ == 0)) {
    cv_.Wait(&mutex_);
  }
  allowance_ = 0;
}

void RecoveryScheduler::AfterLiveFrame() {
  MutexLock lock(&mutex_);
  if (bounded()) {
    allowance_ = keyframes_per_frame_;
    cv_.SignalAll();
    return;
  }
  while (!(triggers_done_ >= triggers_sent_ || error_ || lifted_)) cv_.Wait(&mutex_);
}

void RecoveryScheduler::Lift() {
  MutexLock lock(&mutex_);
  lifted_ = true;
  cv_.SignalAll();
}

void RecoveryScheduler::TakeKeyframeAllowance() {
  if (!bounded()) return;
  MutexLock lock(&mutex_);
  ++allowance_waiters_;
  while (!(allowance_ > 0 || lifted_)) cv_.Wait(&mutex_);
  --allowance_waiters_;
  if (allowance_ > 0) --allowance_;
  ++keyframes_in_flight_;
  cv_.SignalAll();
}

void RecoveryScheduler::ReleaseKeyframeAllowance() {
  if (!bounded()) return;
  MutexLock lock(&mutex_);
  --keyframes_in_flight_;
  cv_.SignalAll();
}

void RecoveryScheduler::TriggerDone() {
  MutexLock lock(&mutex_);
  ++triggers_done_;
  cv_.SignalAll();
}

void RecoveryScheduler::WorkerFailed(std::exception_ptr error) {
  MutexLock lock(&mutex_);
  if (!error_) error_ = error;
  cv_.SignalAll();
}

std::exception_ptr RecoveryScheduler::error() const {
  MutexLock lock(&mutex_);
  return error_;
}

}  // namespace slamdb
