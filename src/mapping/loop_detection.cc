#include "mapping/loop_detection.h"

#include <algorithm>

#include "util/check.h"

namespace slamdb {
namespace {

bool Intersect(const std::vector<frame_t>& a, const std::vector<frame_t>& b) {
  auto ia = a.begin();
  auto ib = b.begin();
  while (ia != a.end() && ib != b.end()) {
    if (*ia < *ib) {
      ++ia;
    } else if (*ib < *ia) {
      ++ib;
    } else {
      return true;
    }
  }
  return false;
}

// The recognized Sim(3) (x_a = S x_b, camera coordinates) against what the
// map says about the same relative pose: the correction a loop asks for.
Sim3d DriftOf(const Keyframe& a, const Keyframe& b, const Sim3d& a_from_b) {
  return a_from_b * Sim3d::FromRigid(a.cam_from_world * b.cam_from_world.Inverse()).Inverse();
}

int NumWordsOf(const std::shared_ptr<const Vocabulary>& vocabulary) {
  THROW_CHECK(vocabulary != nullptr && !vocabulary->empty());
  return vocabulary->NumWords();
}

}  // namespace

std::vector<frame_t> CovisibilityGroup(const Map& map, frame_t keyframe_id) {
  std::vector<frame_t> group{keyframe_id};
  for (const auto& [id, shared] : map.Covisible(keyframe_id)) group.push_back(id);
  std::sort(group.begin(), group.end());
  return group;
}

bool LoopDetectionOptions::Check() const {
  return min_keyframes >= 0 && min_keyframes_since_loop >= 0 && consistency >= 0 &&
         candidates.Check() &&
         node_levels_up >= 0 && matching.Check() && min_matches >= 3 && sim3.Check() &&
         min_keyframes_to_merge >= 1 && min_merge_inliers >= 0 &&
         min_loop_inliers >= 0 && merge_check.Check();
}

LoopDetector::LoopDetector(const LoopDetectionOptions& options,
                           std::shared_ptr<const Vocabulary> vocabulary,
                           const MappingContext& context)
    : options_(options),
      vocabulary_(std::move(vocabulary)),
      context_(context),
      database_(NumWordsOf(vocabulary_), KeyframeDatabaseOptions()) {
  THROW_CHECK(options_.Check());
}

void LoopDetector::Erase(frame_t keyframe_id) {
  database_.Erase(keyframe_id);
  nodes_.erase(keyframe_id);
}

std::optional<DetectedLoop> LoopDetector::Process(const Map& map, frame_t keyframe_id,
                                                  LoopDetectionStats* stats) {
  return Recognize(map, keyframe_id, {}, stats).loop;
}

PlaceRecognitionResult LoopDetector::Recognize(const Map& map, frame_t keyframe_id,
                                               const std::vector<const Map*>& other_maps,
                                               LoopDetectionStats* stats) {
  const Keyframe& keyframe = map.keyframe(keyframe_id);
  BowVector bow;
  FeatureVector nodes;
  vocabulary_->Transform(keyframe.features->descriptors.data(), keyframe.features->size(),
                         options_.node_levels_up, &bow, &nodes);
  nodes_[keyframe_id] = std::move(nodes);
  ++keyframes_seen_[map.id()];
  PlaceRecognitionResult result;
  result.merge = FindMerge(map, keyframe_id, bow, other_maps, stats);
  if (!result.merge) result.loop = FindLoop(map, keyframe_id, bow, stats);
  database_.Add(map.id(), keyframe_id, bow);
  return result;
}

void LoopDetector::MapMerged(map_t from, map_t into) {
  database_.MoveMap(from, into);
  keyframes_seen_[into] += keyframes_seen_[from];
  keyframes_seen_.erase(from);
  last_loop_.erase(from);
  last_loop_[into] = keyframes_seen_[into];
  groups_.clear();
  merge_groups_.clear();
}

std::optional<DetectedLoop> LoopDetector::FindLoop(const Map& map, frame_t keyframe_id,
                                                   const BowVector& bow,
                                                   LoopDetectionStats* stats) {
  const int64_t seen = keyframes_seen_[map.id()];
  auto last = last_loop_.find(map.id());
  if (seen < options_.min_keyframes ||
      (last != last_loop_.end() && seen - last->second < options_.min_keyframes_since_loop)) {
    return std::nullopt;
  }
  const std::vector<frame_t> candidates = Candidates(map, keyframe_id, bow);
  const std::vector<const Map*> maps(candidates.size(), &map);
  const std::vector<frame_t> consistent = ConsistentCandidates(maps, candidates, &groups_);
  if (stats != nullptr) {
    stats->candidates = static_cast<int>(candidates.size());
    stats->consistent_candidates = static_cast<int>(consistent.size());
  }
  for (frame_t candidate : consistent) {
    std::optional<DetectedLoop> loop = Verify(map, keyframe_id, bow, map, candidate);
    if (!loop || loop->num_inliers < options_.min_loop_inliers) continue;
    if (options_.check_loops) {
      if (!CheckAndRefine(map, keyframe_id, map, candidate, &*loop).passed) continue;
      loop->drift = DriftOf(map.keyframe(keyframe_id), map.keyframe(candidate),
                            loop->keyframe_from_loop_keyframe);
    }
    last_loop_[map.id()] = seen;
    groups_.clear();
    return loop;
  }
  return std::nullopt;
}

std::optional<DetectedMerge> LoopDetector::FindMerge(const Map& map, frame_t keyframe_id,
                                                     const BowVector& bow,
                                                     const std::vector<const Map*>& other_maps,
                                                     LoopDetectionStats* stats) {
  if (other_maps.empty() ||
      static_cast<int>(map.NumKeyframes()) < options_.min_keyframes_to_merge) {
    return std::nullopt;
  }
  const auto scored = MergeCandidates(map, keyframe_id, bow, other_maps);
  std::vector<const Map*> maps;
  std::vector<frame_t> candidates;
  for (const auto& [other, id] : scored) {
    maps.push_back(other);
    candidates.push_back(id);
  }
  const std::vector<frame_t> consistent = ConsistentCandidates(maps, candidates, &merge_groups_);
  if (stats != nullptr) {
    stats->merge_candidates = static_cast<int>(candidates.size());
    stats->consistent_merge_candidates = static_cast<int>(consistent.size());
  }
  for (frame_t candidate : consistent) {
    const Map& other = *maps[std::find(candidates.begin(), candidates.end(), candidate) -
                             candidates.begin()];
    std::optional<DetectedLoop> match = Verify(map, keyframe_id, bow, other, candidate);
    if (!match || match->num_inliers < options_.min_merge_inliers) continue;
    DetectedMerge merge;
    if (options_.check_merges) {
      merge.check = CheckAndRefine(map, keyframe_id, other, candidate, &*match);
      if (!merge.check.passed) {
        if (stats != nullptr) ++stats->merge_checks_failed;
        continue;
      }
    }
    merge.into_map_id = other.id();
    // x_into = T_b^-1 S^-1 T_a x: through both keyframes' cameras.
    merge.into_from_from =
        Sim3d::FromRigid(other.keyframe(candidate).cam_from_world.Inverse()) *
        match->keyframe_from_loop_keyframe.Inverse() *
        Sim3d::FromRigid(map.keyframe(keyframe_id).cam_from_world);
    match->drift = Sim3d();
    merge.match = std::move(*match);
    merge_groups_.clear();
    return merge;
  }
  return std::nullopt;
}

Sim3CheckResult LoopDetector::CheckAndRefine(const Map& map, frame_t keyframe_id,
                                             const Map& candidate_map, frame_t candidate_id,
                                             DetectedLoop* match) const {
  const Rigid3d& candidate_from_world = candidate_map.keyframe(candidate_id).cam_from_world;
  const Sim3CheckResult check = CheckSim3ByProjection(
      map, keyframe_id, candidate_map, candidate_id,
      match->keyframe_from_loop_keyframe * Sim3d::FromRigid(candidate_from_world), context_,
      options_.merge_check);
  if (check.passed) {
    // x_keyframe = S_cw T_candidate^-1 x_candidate.
    match->keyframe_from_loop_keyframe =
        check.cam_from_candidate_world * Sim3d::FromRigid(candidate_from_world.Inverse());
  }
  return check;
}

std::optional<double> LoopDetector::MinScore(const Map& map, frame_t keyframe_id,
                                             const BowVector& bow) const {
  // The lowest score against the keyframe's own neighbours: a candidate must
  // look at least as much like it.
  const auto connected = map.Covisible(keyframe_id, context_.min_covisibility_weight);
  std::optional<double> min_score;
  for (const auto& [id, shared] : connected) {
    if (!database_.Contains(id)) continue;
    const double score = ScoreL1(bow, database_.BowOf(id));
    min_score = min_score ? std::min(*min_score, score) : score;
  }
  return min_score;
}

std::vector<frame_t> LoopDetector::Candidates(const Map& map, frame_t keyframe_id,
                                              const BowVector& bow) const {
  const std::optional<double> min_score = MinScore(map, keyframe_id, bow);
  if (!min_score) return {};
  PlaceQuery query;
  query.map_id = map.id();
  query.exclude = CovisibilityGroup(map, keyframe_id);
  query.max_results = 50;
  std::vector<PlaceCandidate> scored = database_.Query(bow, query);
  scored.erase(std::remove_if(scored.begin(), scored.end(),
                              [&](const PlaceCandidate& c) {
                                return c.score < *min_score || !map.HasKeyframe(c.frame_id);
                              }),
               scored.end());
  return BestOfCovisibilityGroups(scored, map, options_.candidates);
}

std::vector<std::pair<const Map*, frame_t>> LoopDetector::MergeCandidates(
    const Map& map, frame_t keyframe_id, const BowVector& bow,
    const std::vector<const Map*>& other_maps) const {
  const std::optional<double> min_score = MinScore(map, keyframe_id, bow);
  if (!min_score) return {};
  PlaceQuery query;
  query.exclude_map_id = map.id();
  query.max_results = 50;
  const std::vector<PlaceCandidate> scored = database_.Query(bow, query);
  std::vector<std::pair<const Map*, frame_t>> result;
  for (const Map* other : other_maps) {
    if (static_cast<int>(other->NumKeyframes()) < options_.min_keyframes_to_merge) continue;
    std::vector<PlaceCandidate> in_other;
    for (const PlaceCandidate& c : scored) {
      if (c.map_id == other->id() && c.score >= *min_score && other->HasKeyframe(c.frame_id)) {
        in_other.push_back(c);
      }
    }
    for (frame_t id : BestOfCovisibilityGroups(in_other, *other, options_.candidates)) {
      result.emplace_back(other, id);
    }
  }
  return result;
}

std::vector<frame_t> LoopDetector::ConsistentCandidates(
    const std::vector<const Map*>& candidate_maps, const std::vector<frame_t>& candidates,
    std::vector<ConsistentGroup>* groups) const {
  std::vector<ConsistentGroup> current;
  std::vector<bool> extended(groups->size(), false);
  std::vector<frame_t> consistent;
  for (size_t k = 0; k < candidates.size(); ++k) {
    const frame_t candidate = candidates[k];
    const std::vector<frame_t> group = CovisibilityGroup(*candidate_maps[k], candidate);
    bool enough = false, continues_some = false;
    for (size_t g = 0; g < groups->size(); ++g) {
      if (!Intersect(group, (*groups)[g].keyframes)) continue;
      continues_some = true;
      const int consistency = (*groups)[g].consistency + 1;
      if (!extended[g]) {
        current.push_back({group, consistency});
        extended[g] = true;
      }
      if (consistency >= options_.consistency && !enough) {
        consistent.push_back(candidate);
        enough = true;
      }
    }
    if (!continues_some) current.push_back({group, 0});
    if (!continues_some && options_.consistency == 0) consistent.push_back(candidate);
  }
  *groups = std::move(current);
  return consistent;
}

std::optional<DetectedLoop> LoopDetector::Verify(const Map& map, frame_t keyframe_id,
                                                 const BowVector& bow,
                                                 const Map& candidate_map,
                                                 frame_t candidate_id) const {
  const Keyframe& a = map.keyframe(keyframe_id);
  const Keyframe& b = candidate_map.keyframe(candidate_id);
  const std::vector<std::pair<int, int>> matches = MatchUnderSameNodes(
      nodes_.at(keyframe_id), *a.features, MappedKeypoints(map, a), nodes_.at(candidate_id),
      *b.features, MappedKeypoints(candidate_map, b), options_.matching);
  if (static_cast<int>(matches.size()) < options_.min_matches) return std::nullopt;
  std::vector<Sim3Correspondence> correspondences;
  correspondences.reserve(matches.size());
  for (const auto& [ia, ib] : matches) {
    const Keypoint& ka = a.keypoints()[ia];
    const Keypoint& kb = b.keypoints()[ib];
    Sim3Correspondence c;
    c.point1 = a.cam_from_world * map.point(a.point_ids[ia]).position;
    c.point2 = b.cam_from_world * candidate_map.point(b.point_ids[ib]).position;
    c.pixel1 = Eigen::Vector2d(ka.u, ka.v);
    c.pixel2 = Eigen::Vector2d(kb.u, kb.v);
    c.sigma2_1 = context_.Sigma2Of(ka.octave);
    c.sigma2_2 = context_.Sigma2Of(kb.octave);
    correspondences.push_back(c);
  }
  const Sim3Result sim3 = EstimateSim3(correspondences, context_.K, options_.sim3);
  if (!sim3.success) return std::nullopt;
  DetectedLoop loop;
  loop.keyframe_id = keyframe_id;
  loop.loop_keyframe_id = candidate_id;
  loop.keyframe_from_loop_keyframe = sim3.cam1_from_cam2;
  loop.drift = DriftOf(a, b, sim3.cam1_from_cam2);
  loop.num_matches = static_cast<int>(matches.size());
  loop.num_inliers = sim3.num_inliers;
  for (size_t k = 0; k < matches.size(); ++k) {
    if (sim3.inlier_mask[k]) {
      loop.point_matches.emplace_back(a.point_ids[matches[k].first],
                                      b.point_ids[matches[k].second]);
    }
  }
  loop.score = ScoreL1(bow, database_.BowOf(candidate_id));
  return loop;
}

}  // namespace slamdb
