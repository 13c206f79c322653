// The global bundle adjustment after a loop or a merge, in its own thread
// (ORB-SLAM's LoopClosing::RunGlobalBundleAdjustment), so that local mapping,
// and the tracker waiting for its keyframes, go on while it runs.
//
// The mapping thread takes a job from the map (MakeGlobalBaJob: the
// whole-map problem, plain values); GlobalBaWorker runs BundleAdjust on it in
// its thread; back in the mapping thread, ApplyGlobalBa writes the result
// into the map as it is by then:
//   - keyframes and points of the job take their adjusted values;
//   - keyframes made since follow, in id order, their most covisible
//     keyframe that has a new pose (one of the job's or one followed before),
//     keeping their pose relative to it;
//   - points made since follow their first keyframe (else the first
//     observing keyframe with a new pose), keeping their position in it;
//   - what was erased since is skipped; the outlier observations that are
//     still there are erased.
// This is ORB-SLAM's propagation through the spanning tree, with
// covisibility (slamdb keeps no tree) choosing the parent.
//
// In --sequential runs the global BA stays inline (GlobalBundleAdjust in
// local_ba.h), at the same point, so the run stays deterministic.
//
// Thread safety: GlobalBaWorker's methods from one thread (the mapping
// thread); the job runs in the worker's own thread on its own copy.
#pragma once

#include <atomic>
#include <exception>
#include <optional>
#include <thread>
#include <vector>

#include "estimators/bundle_adjustment.h"
#include "mapping/local_ba.h"
#include "mapping/map_editor.h"
#include "mapping/mapping_context.h"
#include "util/mutex.h"

namespace slamdb {

struct GlobalBaJob {
  map_t map_id = kInvalidMapId;
  BundleAdjustmentProblem problem;  // Every keyframe free but the gauge.
};

struct GlobalBaOutcome {
  GlobalBaJob job;
  BundleAdjustmentResult result;
  double ms = 0;  // Time BundleAdjust took in the worker's thread.
};

// The whole-map problem of `map` (WholeMapWindow, gauge `gauge_keyframe`).
GlobalBaJob MakeGlobalBaJob(const Map& map, frame_t gauge_keyframe);

// Applies `outcome` to the map of `editor` (see the top). The summary's
// counts are the job's; ran is false (and nothing changes) when the
// adjustment failed or was stopped.
LocalBundleAdjustmentSummary ApplyGlobalBa(const GlobalBaOutcome& outcome,
                                           const MappingContext& context,
                                           int min_observations_after_erase,
                                           MapEditor* editor);

class GlobalBaWorker {
 public:
  // `options.stop` is the worker's own (a new job or Cancel stops the
  // running one); scale_factor is taken from `context`.
  GlobalBaWorker(const MappingContext& context, BundleAdjustmentOptions options);
  // Stops a running job and joins.
  ~GlobalBaWorker();
  GlobalBaWorker(const GlobalBaWorker&) = delete;
  GlobalBaWorker& operator=(const GlobalBaWorker&) = delete;

  // Runs `job` in the worker's thread. A job still running is stopped first
  // and its outcome dropped, as is a finished one not taken (a new loop or
  // merge makes it stale).
  void Start(GlobalBaJob job);
  // Stops a running job; drops its outcome and a finished one's.
  void Cancel();
  // Whether a job was started and its outcome not yet taken or dropped.
  bool Pending() const { return thread_.joinable(); }
  // The outcome of the job once it has finished (once); with `wait`, blocks
  // until it has. Nothing when no job is pending, or (without wait) while
  // it still runs. Rethrows what BundleAdjust threw in the job.
  std::optional<GlobalBaOutcome> Take(bool wait);

 private:
  void Join();

  const Eigen::Matrix3d K_;
  BundleAdjustmentOptions options_;
  std::atomic<bool> stop_{false};
  Mutex mutex_;
  bool done_ GUARDED_BY(mutex_) = false;
  std::optional<GlobalBaOutcome> outcome_ GUARDED_BY(mutex_);
  std::exception_ptr error_ GUARDED_BY(mutex_);
  std::thread thread_;
};

}  // namespace slamdb
