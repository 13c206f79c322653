// The keyframe database of place recognition (ORB-SLAM's KeyFrameDatabase on
// DBoW2's inverted file): per vocabulary word, the keyframes whose BoW vector
// has it. A query scores only the keyframes sharing words with it (L1 score,
// bow_vector.h), so its cost follows the length of the query words' lists,
// not the number of keyframes; words in more than max_postings_per_word
// keyframes are skipped by queries (stop words: frequent, so they say little
// about the place, and they would make the cost grow with the map). The
// candidates are chosen by the score over the words looked up; the ones
// returned carry their whole L1 score.
//
// Keyframes of every map are in one database, each tagged with its map, so a
// query can look in one map or in all.
//
// Thread safety: every method locks an internal mutex (the mapping stage adds
// and erases keyframes while the tracker queries). Deterministic: results are
// ordered by score, then keyframe id.
#pragma once

#include <cstdint>
#include <optional>
#include <unordered_map>
#include <vector>

#include "place/bow_vector.h"
#include "scene/types.h"
#include "util/mutex.h"

namespace slamdb {

struct KeyframeDatabaseOptions {
  // Words in more keyframes than this are stop words; 0: no limit. With 100,
  // a query on 10,000 keyframes (place_bench) costs what it costs on 1,000
  // (55 us against 1.6 ms without stop words) and still finds its place.
  int max_postings_per_word = 100;

  bool Check() const { return max_postings_per_word >= 0; }
};

struct PlaceQuery {
  // Only keyframes of this map, when set.
  std::optional<map_t> map_id;
  // No keyframes of this map, when set (merge detection looks in the others).
  std::optional<map_t> exclude_map_id;
  // Keyframes not to return (e.g. the query keyframe and its neighbours).
  std::vector<frame_t> exclude;
  // Keyframes sharing fewer words than this share of the best one's are
  // dropped before scoring (ORB-SLAM: 0.8).
  double min_common_words_ratio = 0.8;
  // And fewer than this many words.
  int min_common_words = 1;
  // At most this many results, best first.
  int max_results = 10;
};

struct PlaceCandidate {
  map_t map_id = kInvalidMapId;
  frame_t frame_id = kInvalidFrameId;
  int common_words = 0;
  double score = 0;  // L1 score against the query.
};

struct PlaceQueryStats {
  int words = 0;          // Query words looked up.
  int skipped_words = 0;  // Stop words (list over the limit).
  int64_t postings = 0;   // Inverted-file entries visited.
  int candidates = 0;     // Keyframes sharing a word.
};

class KeyframeDatabase {
 public:
  KeyframeDatabase(int num_words, const KeyframeDatabaseOptions& options);

  // Adds (or replaces) a keyframe. Words outside the vocabulary are a
  // precondition violation.
  void Add(map_t map_id, frame_t frame_id, const BowVector& bow);
  // Does nothing for an unknown keyframe.
  void Erase(frame_t frame_id);
  // Moves every keyframe of `from` into map `into` (a map merge).
  void MoveMap(map_t from, map_t into);

  bool Contains(frame_t frame_id) const;
  size_t size() const;
  // The BoW vector stored for a keyframe (empty when unknown).
  BowVector BowOf(frame_t frame_id) const;

  std::vector<PlaceCandidate> Query(const BowVector& bow,
                                    const PlaceQuery& query,
                                    PlaceQueryStats* stats = nullptr) const;

 private:
  struct Posting {
    uint32_t slot;
    float weight;
  };
  struct Entry {
    map_t map_id;
    frame_t frame_id;
    BowVector bow;
  };

  KeyframeDatabaseOptions options_;
  mutable Mutex mutex_;
  std::vector<std::vector<Posting>> inverted_ GUARDED_BY(mutex_);  // Per word.
  // Dense slots (reused after Erase) so a query accumulates into arrays.
  std::vector<std::optional<Entry>> slots_ GUARDED_BY(mutex_);
  std::vector<uint32_t> free_slots_ GUARDED_BY(mutex_);
  std::unordered_map<frame_t, uint32_t> slot_of_ GUARDED_BY(mutex_);
  // Query scratch, sized like slots_, zero between queries.
  mutable std::vector<int> common_ GUARDED_BY(mutex_);
  mutable std::vector<double> score_ GUARDED_BY(mutex_);
};

}  // namespace slamdb
