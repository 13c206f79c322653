#include "place/candidate_groups.h"

#include <algorithm>
#include <unordered_map>

namespace slamdb {

std::vector<frame_t> BestOfCovisibilityGroups(const std::vector<PlaceCandidate>& scored,
                                              const Map& map,
                                              const CandidateGroupOptions& options) {
  std::unordered_map<frame_t, double> score_of;
  for (const PlaceCandidate& c : scored) score_of[c.frame_id] = c.score;
  struct Group {
    double score;
    frame_t best;
  };
  std::vector<Group> groups;
  double best_group = 0;
  for (const PlaceCandidate& c : scored) {
    Group group{c.score, c.frame_id};
    double best_score = c.score;
    const auto neighbours = map.Covisible(c.frame_id);
    for (size_t n = 0; n < neighbours.size() && static_cast<int>(n) < options.group_size; ++n) {
      auto it = score_of.find(neighbours[n].first);
      if (it == score_of.end()) continue;
      group.score += it->second;
      if (it->second > best_score) {
        best_score = it->second;
        group.best = it->first;
      }
    }
    best_group = std::max(best_group, group.score);
    groups.push_back(group);
  }
  std::stable_sort(groups.begin(), groups.end(),
                   [](const Group& a, const Group& b) { return a.score > b.score; });
  std::vector<frame_t> candidates;
  for (const Group& g : groups) {
    if (g.score < options.min_ratio * best_group) break;
    if (std::find(candidates.begin(), candidates.end(), g.best) != candidates.end()) continue;
    candidates.push_back(g.best);
    if (static_cast<int>(candidates.size()) >= options.max_candidates) break;
  }
  return candidates;
}

}  // namespace slamdb
