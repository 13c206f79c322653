#include "place/keyframe_database.h"

#include <algorithm>
#include <cmath>
#include <unordered_set>

#include "util/check.h"

namespace slamdb {

KeyframeDatabase::KeyframeDatabase(int num_words,
                                   const KeyframeDatabaseOptions& options)
    : options_(options), inverted_(num_words) {
  THROW_CHECK(num_words > 0 && options.Check());
}

void KeyframeDatabase::Add(map_t map_id, frame_t frame_id,
                           const BowVector& bow) {
  Erase(frame_id);
  MutexLock lock(&mutex_);
  uint32_t slot;
  if (!free_slots_.empty()) {
    slot = free_slots_.back();
    free_slots_.pop_back();
  } else {
    slot = static_cast<uint32_t>(slots_.size());
    slots_.emplace_back();
    common_.push_back(0);
    score_.push_back(0);
  }
  for (const auto& [word, weight] : bow.entries) {
    THROW_CHECK(word < inverted_.size());
    inverted_[word].push_back({slot, weight});
  }
  slots_[slot] = Entry{map_id, frame_id, bow};
  slot_of_[frame_id] = slot;
}

void KeyframeDatabase::Erase(frame_t frame_id) {
  MutexLock lock(&mutex_);
  auto it = slot_of_.find(frame_id);
  if (it == slot_of_.end()) return;
  const uint32_t slot = it->second;
  for (const auto& entry : slots_[slot]->bow.entries) {
    std::vector<Posting>& list = inverted_[entry.first];
    list.erase(std::remove_if(list.begin(), list.end(),
                              [slot](const Posting& p) { return p.slot == slot; }),
               list.end());
  }
  slots_[slot].reset();
  free_slots_.push_back(slot);
  slot_of_.erase(it);
}

void KeyframeDatabase::MoveMap(map_t from, map_t into) {
  MutexLock lock(&mutex_);
  for (auto& entry : slots_) {
    if (entry && entry->map_id == from) entry->map_id = into;
  }
}

bool KeyframeDatabase::Contains(frame_t frame_id) const {
  MutexLock lock(&mutex_);
  return slot_of_.count(frame_id) > 0;
}

size_t KeyframeDatabase::size() const {
  MutexLock lock(&mutex_);
  return slot_of_.size();
}

BowVector KeyframeDatabase::BowOf(frame_t frame_id) const {
  MutexLock lock(&mutex_);
  auto it = slot_of_.find(frame_id);
  return it == slot_of_.end() ? BowVector{} : slots_[it->second]->bow;
}

std::vector<PlaceCandidate> KeyframeDatabase::Query(
    const BowVector& bow, const PlaceQuery& query,
    PlaceQueryStats* stats) const {
  MutexLock lock(&mutex_);
  PlaceQueryStats local_stats;
  std::vector<uint32_t> touched;
  for (const auto& [word, weight] : bow.entries) {
    if (word >= inverted_.size()) continue;
    const std::vector<Posting>& list = inverted_[word];
    ++local_stats.words;
    if (options_.max_postings_per_word > 0 &&
        static_cast<int>(list.size()) > options_.max_postings_per_word) {
      ++local_stats.skipped_words;
      continue;
    }
    local_stats.postings += static_cast<int64_t>(list.size());
    const double q = weight;
    for (const Posting& p : list) {
      if (common_[p.slot] == 0) touched.push_back(p.slot);
      ++common_[p.slot];
      // |q| + |w| - |q - w| of the L1 score (weights are >= 0).
      score_[p.slot] += q + p.weight - std::fabs(q - p.weight);
    }
  }
  local_stats.candidates = static_cast<int>(touched.size());

  const std::unordered_set<frame_t> excluded(query.exclude.begin(),
                                             query.exclude.end());
  int max_common = 0;
  for (uint32_t slot : touched) {
    const Entry& e = *slots_[slot];
    if ((query.map_id && e.map_id != *query.map_id) ||
        (query.exclude_map_id && e.map_id == *query.exclude_map_id) ||
        excluded.count(e.frame_id)) {
      common_[slot] = -common_[slot];  // Marked out; reset below.
      continue;
    }
    max_common = std::max(max_common, common_[slot]);
  }
  const int min_common = std::max(
      query.min_common_words,
      static_cast<int>(std::ceil(query.min_common_words_ratio * max_common)));
  std::vector<PlaceCandidate> results;
  for (uint32_t slot : touched) {
    if (common_[slot] >= min_common && common_[slot] > 0) {
      const Entry& e = *slots_[slot];
      results.push_back({e.map_id, e.frame_id, common_[slot], 0.5 * score_[slot]});
    }
    common_[slot] = 0;
    score_[slot] = 0;
  }
  const auto better = [](const PlaceCandidate& a, const PlaceCandidate& b) {
    if (a.score != b.score) return a.score > b.score;
    return a.frame_id < b.frame_id;
  };
  std::sort(results.begin(), results.end(), better);
  if (static_cast<int>(results.size()) > query.max_results) {
    results.resize(std::max(0, query.max_results));
  }
  if (local_stats.skipped_words > 0) {
    // The accumulated scores left the stop words out: the results get their
    // whole L1 score, comparable with ScoreL1 of any two vectors.
    for (PlaceCandidate& c : results) c.score = ScoreL1(bow, slots_[slot_of_.at(c.frame_id)]->bow);
    std::sort(results.begin(), results.end(), better);
  }
  if (stats != nullptr) *stats = local_stats;
  return results;
}

}  // namespace slamdb
