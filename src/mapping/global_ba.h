// The global bundle adjustment after a loop or a merge, in its own thread
// (ORB-SLAM's LoopClosing::RunGlobalBundleAdjustment), so that local mapping,
// and the tracker waiting for its keyframes, go on while it runs.
//
// The mapping thread takes a job from the map (MakeGlobalBaJob: the
// whole-map problem, plain values); LocalMapper runs it (RunGlobalBaJob) in a
// BackgroundTask, which a newer job (a later loop or merge, in any map)
// stops; back in the map owner's thread, ApplyGlobalBa writes the result
// into the map as it is by then:
//   - keyframes and points of the job take their adjusted values;
//   - keyframes made since follow, keeping their pose relative to it, the
//     keyframe they share most points with among those with a new pose
//     (the job's first, then, round by round, those that followed: a chain
//     of new keyframes follows from its end that touches the job, whatever
//     the order of their ids); those that find none keep their pose;
//   - points made since follow their first keyframe (else the first
//     observing keyframe with a new pose), keeping their position in it;
//   - what was erased since is skipped; the outlier observations that are
//     still there (the same keypoint) are erased.
// This is ORB-SLAM's propagation through the spanning tree, with
// covisibility (slamdb keeps no tree) choosing the parent.
//
// In --sequential runs the global BA stays inline (GlobalBundleAdjust in
// local_ba.h), at the same point, so the run stays deterministic.
//
// Thread safety: none needed; the job is a copy, ApplyGlobalBa the map
// owner's.
#pragma once

#include <atomic>

#include "estimators/bundle_adjustment.h"
#include "mapping/local_ba.h"
#include "mapping/map_editor.h"
#include "mapping/mapping_context.h"

namespace slamdb {

struct GlobalBaJob {
  map_t map_id = kInvalidMapId;
  BundleAdjustmentProblem problem;  // Every keyframe free but the gauge.
};

struct GlobalBaOutcome {
  GlobalBaJob job;
  BundleAdjustmentResult result;
  double ms = 0;  // Time BundleAdjust took.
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

// Runs the job's adjustment (BundleAdjust with `options`, the pyramid's
// scale factor and `stop` set): what LocalMapper runs in its BackgroundTask
// (util/background_task.h). Pure, like BundleAdjust.
GlobalBaOutcome RunGlobalBaJob(GlobalBaJob job, const MappingContext& context,
                               BundleAdjustmentOptions options, const std::atomic<bool>& stop);

}  // namespace slamdb
