#include "app/recovery_scheduler.h"

namespace slamdb {

RecoveryScheduler::RecoveryScheduler(int keyframes_per_frame)
    : keyframes_per_frame_(keyframes_per_frame) {}

void RecoveryScheduler::TriggerSent() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++triggers_sent_;
}

void RecoveryScheduler::CloseKeyframeWindow() {
  if (!bounded()) return;
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait(lock, [&] {
    return (allowance_waiters_ == 0 || allowance_ == 0) && keyframes_in_flight_ == 0;
  });
  allowance_ = 0;
}

void RecoveryScheduler::AfterLiveFrame() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (bounded()) {
    allowance_ = keyframes_per_frame_;
    cv_.notify_all();
    return;
  }
  cv_.wait(lock, [&] { return triggers_done_ >= triggers_sent_ || error_ || lifted_; });
}

void RecoveryScheduler::Lift() {
  std::lock_guard<std::mutex> lock(mutex_);
  lifted_ = true;
  cv_.notify_all();
}

void RecoveryScheduler::TakeKeyframeAllowance() {
  if (!bounded()) return;
  std::unique_lock<std::mutex> lock(mutex_);
  ++allowance_waiters_;
  cv_.wait(lock, [&] { return allowance_ > 0 || lifted_; });
  --allowance_waiters_;
  if (allowance_ > 0) --allowance_;
  ++keyframes_in_flight_;
  cv_.notify_all();
}

void RecoveryScheduler::ReleaseKeyframeAllowance() {
  if (!bounded()) return;
  std::lock_guard<std::mutex> lock(mutex_);
  --keyframes_in_flight_;
  cv_.notify_all();
}

void RecoveryScheduler::TriggerDone() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++triggers_done_;
  cv_.notify_all();
}

void RecoveryScheduler::WorkerFailed(std::exception_ptr error) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!error_) error_ = error;
  cv_.notify_all();
}

std::exception_ptr RecoveryScheduler::error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return error_;
}

}  // namespace slamdb
