// When the recovery worker's keyframes may reach local mapping in threaded
// mode, and when the tracker waits for the worker.
//
// Bounded policy (keyframes_per_frame > 0): recovered keyframes go to local
// mapping only between two live frames, so the tracker never tracks while
// local mapping works on one (it would see local mapping busy, propose no
// keyframe of its own and could run off the map). After each live frame the
// worker is granted keyframes_per_frame keyframes; it waits for a grant, and
// the tracker waits, before its next frame, for the keyframe in flight.
// Unlimited policy (<= 0): no grants; after each live frame the tracker waits
// until the worker has processed every trigger sent (the recovery paper's
// behaviour). Lift() ends both limits when no live frame will come.
//
// Thread safety: all methods may be called from any thread; the tracker's
// and the worker's sides are named below.
#pragma once

#include <cstdint>
#include <exception>

#include "util/mutex.h"

namespace slamdb {

class RecoveryScheduler {
 public:
  explicit RecoveryScheduler(int keyframes_per_frame);

  bool bounded() const { return keyframes_per_frame_ > 0; }

  // Tracker side. A trigger is about to be queued for the worker.
  void TriggerSent();
  // Before a live frame (bounded): a worker waiting for a grant takes it and
  // its keyframe is mapped; what is left of the grant lapses.
  void CloseKeyframeWindow();
  // After a live frame: a new grant (bounded), or wait until the worker has
  // done every trigger sent or failed (unlimited).
  void AfterLiveFrame();
  // No more live frames: the worker may finish without grants, and nobody
  // waits for it here.
  void Lift();

  // Worker side. Before a keyframe goes to local mapping (bounded: waits for
  // a grant unless lifted); Release once it is in the map or failed.
  void TakeKeyframeAllowance();
  void ReleaseKeyframeAllowance();
  // A trigger is done (recovered or not).
  void TriggerDone();
  // The worker stopped on `error` (the first one is kept); wakes the waiters.
  void WorkerFailed(std::exception_ptr error);
  std::exception_ptr error() const;

 private:
  const int keyframes_per_frame_;
  mutable Mutex mutex_;
  CondVar cv_;
  int64_t triggers_sent_ GUARDED_BY(mutex_) = 0;
  int64_t triggers_done_ GUARDED_BY(mutex_) = 0;
  int allowance_ GUARDED_BY(mutex_) = 0;
  int allowance_waiters_ GUARDED_BY(mutex_) = 0;
  int keyframes_in_flight_ GUARDED_BY(mutex_) = 0;
  bool lifted_ GUARDED_BY(mutex_) = false;
  std::exception_ptr error_ GUARDED_BY(mutex_);
};

}  // namespace slamdb
