// Local bundle adjustment (ORB-SLAM's Optimizer::LocalBundleAdjustment):
// gathers the window around a new keyframe, hands it to the estimators'
// BundleAdjust and applies the result to the map.
//
// Window: the keyframe and its covisible keyframes are free ("local"); the
// points they observe are optimized; keyframes that observe those points
// without being local are fixed. The map's first keyframe is fixed when it
// is in the window (the gauge), and when some are fixed but fewer than
// min_fixed_keyframes, the oldest local keyframes are fixed too. With no
// fixed keyframe at all the adjustment is skipped (ORB-SLAM3 does the same).
//
// Thread safety: none (mutates the map through the editor).
#pragma once

#include <string>
#include <vector>

#include "estimators/bundle_adjustment.h"
#include "mapping/map_editor.h"
#include "mapping/mapping_context.h"

namespace slamdb {

struct LocalBundleAdjustmentOptions {
  // ORB-SLAM2's schedule: 5 robust (Huber) iterations, then 10 without the
  // robust loss and without the outliers of the first pass. ORB-SLAM3's
  // single pass (max_iterations = 10, second_pass_without_outliers = false)
  // is ~20% faster with the same result on kitti00_200, but a point with
  // one gross outlier can then lose its good observations too.
  // ba.scale_factor is overwritten with the pyramid's.
  BundleAdjustmentOptions ba = [] {
    BundleAdjustmentOptions o;
    o.max_iterations = 5;
    o.second_pass_without_outliers = true;
    o.second_pass_iterations = 10;
    return o;
  }();
  // Most local (free) keyframes, the new one included; 0: every covisible
  // keyframe (ORB-SLAM).
  int max_local_keyframes = 0;
  // Fewest fixed keyframes (the gauge keyframe counts): with fewer, the
  // oldest local keyframes other than the new one are fixed too. A single
  // fixed camera leaves monocular scale free (scaling the window about it
  // changes no reprojection), and successive adjustments let it drift: on
  // vamr_desk with an occluded stretch, where every keyframe is covisible
  // and only the first is fixed, eight local BAs shrank the whole map
  // 0.38x about the first camera. 1 is ORB-SLAM3's window (only the
  // keyframes outside it are fixed). 2 holds vamr_desk's scale (frames
  // 0-389 3.8 -> 1.8 mm, docs/robustness.md); with it, kitti00_200 with a
  // moving object (tracked on 16-40 inliers for 10 frames) needs the
  // temporal triangulation neighbours (point_creation.h) not to be lost.
  int min_fixed_keyframes = 2;

  bool Check() const;
};

struct LocalWindow {
  // The new keyframe first, then its covisible keyframes (most shared first).
  std::vector<frame_t> local_keyframes;
  // Non-local keyframes observing local points, in order of discovery.
  std::vector<frame_t> fixed_keyframes;
  // Points observed by local keyframes, in order of discovery.
  std::vector<point3d_t> points;
};

// The window of keyframe `keyframe_id` (deterministic order).
LocalWindow GatherLocalWindow(const Map& map, frame_t keyframe_id,
                              const MappingContext& context,
                              int max_local_keyframes);

// The BundleAdjust problem of a window: poses of all window keyframes (the
// fixed ones, plus `gauge_keyframe` if local, held constant), the window's
// points, and every observation of those points, point by point in window
// order, keyframes ascending.
BundleAdjustmentProblem BuildLocalProblem(const Map& map,
                                          const LocalWindow& window,
                                          frame_t gauge_keyframe);

struct LocalBundleAdjustmentSummary {
  bool ran = false;
  // Why it did not run or failed ("" when it succeeded).
  std::string skipped_reason;
  int num_free_keyframes = 0;
  int num_fixed_keyframes = 0;
  int num_points = 0;
  int num_observations = 0;
  int num_outliers = 0;    // Observations erased.
  int num_culled_points = 0;  // Points erased because too few remained.
  double initial_cost = 0;
  double final_cost = 0;
  bool stopped = false;  // options.ba.stop ended it early.
};

// The summary's sizes of `problem` (free and fixed keyframes, points,
// observations); the rest is left for the caller.
LocalBundleAdjustmentSummary SummarizeProblem(const BundleAdjustmentProblem& problem);

// Every keyframe of the map free (ids ascending) and every observed point
// (ids ascending), nothing fixed: with the gauge keyframe, a global BA.
LocalWindow WholeMapWindow(const Map& map);

// Moves the oldest local keyframes (lowest ids), never the new one (the
// first), to the fixed ones until `min_fixed` are fixed, counting
// `gauge_keyframe` when it is local; fewer when the window has no more, and
// none when none is fixed (such a window is skipped).
void FixOldestLocalKeyframes(frame_t gauge_keyframe, int min_fixed, LocalWindow* window);

// Runs local BA around `keyframe_id` and applies it: free poses and point
// positions are updated, outlier observations (chi2 above the threshold or
// behind the camera) are erased, and points left with fewer than
// `min_observations_after_erase` observations are erased; the normal and
// depth range of the surviving points are refreshed.
// Throws CheckError if !options.Check().
LocalBundleAdjustmentSummary LocalBundleAdjust(
    frame_t keyframe_id, frame_t gauge_keyframe, const MappingContext& context,
    const LocalBundleAdjustmentOptions& options,
    int min_observations_after_erase, MapEditor* editor);

// Adjusts `window` (as BuildLocalProblem, with `gauge_keyframe` fixed) and
// applies the result as LocalBundleAdjust does. Throws CheckError if
// !options.Check().
LocalBundleAdjustmentSummary AdjustWindow(const LocalWindow& window, frame_t gauge_keyframe,
                                          const MappingContext& context,
                                          const BundleAdjustmentOptions& options,
                                          int min_observations_after_erase,
                                          MapEditor* editor);

// Global bundle adjustment (ORB-SLAM's GlobalBundleAdjustemnt after a loop or
// a merge): every keyframe and point of the map, the gauge keyframe fixed.
LocalBundleAdjustmentSummary GlobalBundleAdjust(frame_t gauge_keyframe,
                                                const MappingContext& context,
                                                const BundleAdjustmentOptions& options,
                                                int min_observations_after_erase,
                                                MapEditor* editor);

}  // namespace slamdb
