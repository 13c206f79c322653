// Candidate keyframes by covisibility group (ORB-SLAM's
// DetectRelocalizationCandidates and DetectLoopCandidates): a scored
// keyframe and its most covisible keyframes that are candidates too form a
// group scored by the sum of their scores; the best keyframe of each group
// that reaches `min_ratio` of the best group's score stands for it. A place
// seen by several keyframes thus beats a single keyframe that happens to
// score high.
#pragma once

#include <vector>

#include "place/keyframe_database.h"
#include "scene/map.h"

namespace slamdb {

struct CandidateGroupOptions {
  int group_size = 10;     // Covisible keyframes per group (ORB-SLAM: 10).
  double min_ratio = 0.75;  // Of the best group's score (ORB-SLAM: 0.75).
  int max_candidates = 1 << 30;

  bool Check() const { return group_size >= 0 && min_ratio >= 0 && min_ratio <= 1 && max_candidates >= 1; }
};

// The groups' best keyframes, best group first (ties: the order of
// `scored`), each once. Keyframes of `scored` must be in `map`.
std::vector<frame_t> BestOfCovisibilityGroups(const std::vector<PlaceCandidate>& scored,
                                              const Map& map,
                                              const CandidateGroupOptions& options);

}  // namespace slamdb
