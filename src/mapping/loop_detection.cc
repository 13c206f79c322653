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
         node_levels_up >= 0 && matching.Check() && min_matches >= 3 && sim3.Check();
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
  const Keyframe& keyframe = map.keyframe(keyframe_id);
  BowVector bow;
  FeatureVector nodes;
  vocabulary_->Transform(keyframe.features->descriptors.data(), keyframe.features->size(),
                         options_.node_levels_up, &bow, &nodes);
  nodes_[keyframe_id] = std::move(nodes);
  const int64_t seen = ++keyframes_seen_[map.id()];
  std::optional<DetectedLoop> loop;
  auto last = last_loop_.find(map.id());
  const bool too_early =
      seen < options_.min_keyframes ||
      (last != last_loop_.end() && seen - last->second < options_.min_keyframes_since_loop);
  if (!too_early) {
    const std::vector<frame_t> candidates = Candidates(map, keyframe_id, bow);
    const std::vector<frame_t> consistent = ConsistentCandidates(map, candidates);
    if (stats != nullptr) {
      stats->candidates = static_cast<int>(candidates.size());
      stats->consistent_candidates = static_cast<int>(consistent.size());
    }
    for (frame_t candidate : consistent) {
      loop = Verify(map, keyframe_id, bow, candidate);
      if (loop) break;
    }
    if (loop) {
      last_loop_[map.id()] = seen;
      groups_.clear();
    }
  }
  database_.Add(map.id(), keyframe_id, bow);
  return loop;
}

std::vector<frame_t> LoopDetector::Candidates(const Map& map, frame_t keyframe_id,
                                              const BowVector& bow) const {
  // The lowest score against the keyframe's own neighbours: a loop candidate
  // must look at least as much like it.
  const auto connected = map.Covisible(keyframe_id, context_.min_covisibility_weight);
  double min_score = 1;
  bool any = false;
  for (const auto& [id, shared] : connected) {
    if (!database_.Contains(id)) continue;
    min_score = std::min(min_score, ScoreL1(bow, database_.BowOf(id)));
    any = true;
  }
  if (!any) return {};
  PlaceQuery query;
  query.map_id = map.id();
  query.exclude = CovisibilityGroup(map, keyframe_id);
  query.max_results = 50;
  std::vector<PlaceCandidate> scored = database_.Query(bow, query);
  scored.erase(std::remove_if(scored.begin(), scored.end(),
                              [&](const PlaceCandidate& c) {
                                return c.score < min_score || !map.HasKeyframe(c.frame_id);
                              }),
               scored.end());
  return BestOfCovisibilityGroups(scored, map, options_.candidates);
}

std::vector<frame_t> LoopDetector::ConsistentCandidates(
    const Map& map, const std::vector<frame_t>& candidates) {
  std::vector<ConsistentGroup> current;
  std::vector<bool> extended(groups_.size(), false);
  std::vector<frame_t> consistent;
  for (frame_t candidate : candidates) {
    const std::vector<frame_t> group = CovisibilityGroup(map, candidate);
    bool enough = false, continues_some = false;
    for (size_t g = 0; g < groups_.size(); ++g) {
      if (!Intersect(group, groups_[g].keyframes)) continue;
      continues_some = true;
      const int consistency = groups_[g].consistency + 1;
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
  groups_ = std::move(current);
  return consistent;
}

std::optional<DetectedLoop> LoopDetector::Verify(const Map& map, frame_t keyframe_id,
                                                 const BowVector& bow,
                                                 frame_t candidate_id) const {
  const Keyframe& a = map.keyframe(keyframe_id);
  const Keyframe& b = map.keyframe(candidate_id);
  const std::vector<std::pair<int, int>> matches = MatchUnderSameNodes(
      nodes_.at(keyframe_id), *a.features, MappedKeypoints(map, a), nodes_.at(candidate_id),
      *b.features, MappedKeypoints(map, b), options_.matching);
  if (static_cast<int>(matches.size()) < options_.min_matches) return std::nullopt;
  std::vector<Sim3Correspondence> correspondences;
  correspondences.reserve(matches.size());
  for (const auto& [ia, ib] : matches) {
    const Keypoint& ka = a.keypoints()[ia];
    const Keypoint& kb = b.keypoints()[ib];
    Sim3Correspondence c;
    c.point1 = a.cam_from_world * map.point(a.point_ids[ia]).position;
    c.point2 = b.cam_from_world * map.point(b.point_ids[ib]).position;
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
  // What the map says about the same relative pose, and the difference.
  const Sim3d in_map = Sim3d::FromRigid(a.cam_from_world * b.cam_from_world.Inverse());
  loop.drift = sim3.cam1_from_cam2 * in_map.Inverse();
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
