// Loop detection (ORB-SLAM's LoopClosing::DetectLoop and ComputeSim3,
// without the correction): each new keyframe of a map is indexed in a
// keyframe database (place/) and compared with the older keyframes of the
// same map that it is not covisible with.
//
//  1. Candidates: keyframes scoring at least the lowest score of the new
//     keyframe against its covisible keyframes, best covisibility groups
//     (ORB-SLAM's DetectLoopCandidates);
//  2. consistency: a candidate's group (it and its covisible keyframes) must
//     share a keyframe with a candidate group of each of the last
//     `consistency` keyframes before it is taken;
//  3. geometry: map points matched between the two keyframes under the same
//     vocabulary nodes, and a Sim(3) by RANSAC with inliers by reprojection
//     in both (estimators/sim3.h).
// A detected loop names both keyframes and the Sim(3) that takes the loop
// keyframe's camera coordinates to the new keyframe's (the drift to undo).
//
// Merge detection (ORB-SLAM3's DetectCommonRegions, merge first): the same
// three steps against the keyframes of the other maps of the atlas, then the
// Sim(3) checked and refined by projecting the candidate's window into the
// keyframe and its neighbours (sim3_check.h). A merge names the other map
// and the Sim(3) from the keyframe's map to it.
//
// Thread safety: none (one owner, the map owner's thread). Deterministic.
#pragma once

#include <memory>
#include <optional>
#include <unordered_map>
#include <vector>

#include "estimators/sim3.h"
#include "mapping/mapping_context.h"
#include "mapping/sim3_check.h"
#include "place/candidate_groups.h"
#include "place/keyframe_database.h"
#include "place/node_matching.h"
#include "place/vocabulary.h"
#include "scene/map.h"

namespace slamdb {

struct LoopDetectionOptions {
  // No loop is looked for before a map has this many keyframes, nor within
  // this many keyframes after the last loop (ORB-SLAM: 10).
  int min_keyframes = 10;
  int min_keyframes_since_loop = 10;
  // Consecutive keyframes whose candidates must agree (ORB-SLAM: 3).
  int consistency = 3;
  // Candidates by covisibility group (ORB-SLAM: 10 neighbours, 0.75).
  CandidateGroupOptions candidates;
  int node_levels_up = 2;
  NodeMatchOptions matching;
  // Map-point matches needed to try a Sim(3) (ORB-SLAM: 20).
  int min_matches = 20;
  Sim3Options sim3;
  // Merges are looked for once both maps have this many keyframes (fewer
  // than loops need: a map that has just begun should join an old one soon).
  int min_keyframes_to_merge = 5;
  // A recognition in another map with fewer Sim(3) inliers is no merge, and
  // the next candidate is tried (LocalMapper sets it to MapMergeOptions').
  int min_merge_inliers = 40;
  // And its Sim(3) must pass the check by projection (sim3_check.h) unless
  // check_merges is false.
  bool check_merges = true;
  Sim3CheckOptions merge_check;
  // The same check (merge_check's options) for loops.
  bool check_loops = false;
  // Likewise for loops (0: every verified candidate is a loop): a weaker one
  // is no loop, the next candidate is tried, and the search goes on with the
  // next keyframe (as ORB-SLAM's ComputeSim3 rejects a loop under 40
  // matches, without waiting min_keyframes_since_loop). LocalMapper sets it
  // to LoopCorrectionOptions' when it corrects loops.
  int min_loop_inliers = 0;

  bool Check() const;
};

// The keyframe and every keyframe covisible with it, sorted by id (a loop's
// side; a candidate's group for the consistency check).
std::vector<frame_t> CovisibilityGroup(const Map& map, frame_t keyframe_id);

struct DetectedLoop {
  frame_t keyframe_id = kInvalidFrameId;       // The new keyframe.
  frame_t loop_keyframe_id = kInvalidFrameId;  // The old one it sees again.
  // x_keyframe = S * x_loop_keyframe (camera coordinates).
  Sim3d keyframe_from_loop_keyframe;
  // keyframe_from_loop_keyframe against the two poses of the map: the
  // correction the loop asks for (identity when the map has not drifted).
  Sim3d drift;
  int num_matches = 0;
  int num_inliers = 0;
  double score = 0;
  // The Sim(3) inliers: (point the keyframe observes, point the loop
  // keyframe observes), the same scene point seen before and after the
  // drift.
  std::vector<std::pair<point3d_t, point3d_t>> point_matches;
};

struct DetectedMerge {
  map_t into_map_id = kInvalidMapId;
  // keyframe_id is the keyframe of the map being merged, loop_keyframe_id
  // the keyframe of into_map_id it was recognized in (drift is unused).
  DetectedLoop match;
  // x_into_world = S * x_world of the keyframe's map.
  Sim3d into_from_from;
  // The check by projection (zeros when LoopDetectionOptions::check_merges
  // is false).
  Sim3CheckResult check;
};

// What place recognition found for a keyframe: at most one of the two.
struct PlaceRecognitionResult {
  std::optional<DetectedMerge> merge;
  std::optional<DetectedLoop> loop;
};

struct LoopDetectionStats {
  int candidates = 0;             // After the score and group filters.
  int consistent_candidates = 0;  // After the consistency check.
  int merge_candidates = 0;       // In other maps, after the filters.
  int consistent_merge_candidates = 0;
  // Merge candidates with enough Sim(3) inliers that failed the check by
  // projection.
  int merge_checks_failed = 0;
};

class LoopDetector {
 public:
  // `vocabulary` must not be null; `context` gives K and the level sigmas.
  LoopDetector(const LoopDetectionOptions& options,
               std::shared_ptr<const Vocabulary> vocabulary,
               const MappingContext& context);

  // Indexes keyframe `keyframe_id` of `map` (present in it) and returns the
  // loop it closes, if any.
  std::optional<DetectedLoop> Process(const Map& map, frame_t keyframe_id,
                                      LoopDetectionStats* stats = nullptr);
  // As Process, looking first for a merge with one of `other_maps` (the
  // atlas's maps but `map`, whose keyframes were indexed by Process); a
  // merge found, no loop is looked for.
  PlaceRecognitionResult Recognize(const Map& map, frame_t keyframe_id,
                                   const std::vector<const Map*>& other_maps,
                                   LoopDetectionStats* stats = nullptr);
  // Forgets a keyframe (culled or moved).
  void Erase(frame_t keyframe_id);
  // Map `from` was merged into `into`: its keyframes are found there, and no
  // loop is looked for in `into` for min_keyframes_since_loop keyframes.
  void MapMerged(map_t from, map_t into);

 private:
  struct ConsistentGroup {
    std::vector<frame_t> keyframes;  // Sorted.
    int consistency = 0;
  };

  std::vector<frame_t> Candidates(const Map& map, frame_t keyframe_id,
                                  const BowVector& bow) const;
  // Candidates in the other maps, with the map each is in.
  std::vector<std::pair<const Map*, frame_t>> MergeCandidates(
      const Map& map, frame_t keyframe_id, const BowVector& bow,
      const std::vector<const Map*>& other_maps) const;
  // The lowest score of `bow` against the keyframe's covisible keyframes
  // (nullopt when none is indexed): a candidate must score at least that.
  std::optional<double> MinScore(const Map& map, frame_t keyframe_id,
                                 const BowVector& bow) const;
  // `candidate_maps[k]` holds candidates[k]; `groups` the state kept.
  std::vector<frame_t> ConsistentCandidates(const std::vector<const Map*>& candidate_maps,
                                            const std::vector<frame_t>& candidates,
                                            std::vector<ConsistentGroup>* groups) const;
  std::optional<DetectedMerge> FindMerge(const Map& map, frame_t keyframe_id,
                                         const BowVector& bow,
                                         const std::vector<const Map*>& other_maps,
                                         LoopDetectionStats* stats);
  std::optional<DetectedLoop> FindLoop(const Map& map, frame_t keyframe_id,
                                       const BowVector& bow, LoopDetectionStats* stats);
  // `bow`: the keyframe's, not yet in the database. `candidate_map` holds
  // candidate_id (`map` for a loop).
  std::optional<DetectedLoop> Verify(const Map& map, frame_t keyframe_id,
                                     const BowVector& bow, const Map& candidate_map,
                                     frame_t candidate_id) const;

  // The merge check of `match` (sim3_check.h); when it passes, the match's
  // Sim(3) becomes the refined one.
  Sim3CheckResult CheckAndRefine(const Map& map, frame_t keyframe_id, const Map& candidate_map,
                                 frame_t candidate_id, DetectedLoop* match) const;

  LoopDetectionOptions options_;
  std::shared_ptr<const Vocabulary> vocabulary_;
  MappingContext context_;
  KeyframeDatabase database_;  // Also holds the keyframes' BoW vectors (BowOf).
  std::unordered_map<frame_t, FeatureVector> nodes_;
  std::vector<ConsistentGroup> groups_;
  std::vector<ConsistentGroup> merge_groups_;
  std::unordered_map<map_t, int64_t> keyframes_seen_;  // Per map.
  std::unordered_map<map_t, int64_t> last_loop_;       // keyframes_seen_ then.
};

}  // namespace slamdb
