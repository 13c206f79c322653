#include "place/keyframe_database.h"

#include "place/candidate_groups.h"

#include <gtest/gtest.h>

namespace slamdb {
namespace {

// A BoW vector with equal weights on `words` (sorted, distinct).
BowVector Bow(const std::vector<word_t>& words) {
  BowVector bow;
  for (word_t w : words) bow.entries.emplace_back(w, 1.0f / words.size());
  return bow;
}

std::vector<frame_t> Ids(const std::vector<PlaceCandidate>& candidates) {
  std::vector<frame_t> ids;
  for (const auto& c : candidates) ids.push_back(c.frame_id);
  return ids;
}

PlaceQuery AnyCommon() {
  PlaceQuery query;
  query.min_common_words_ratio = 0;
  return query;
}

TEST(KeyframeDatabaseTest, RanksKeyframesByScoreWithTheSameOneFirst) {
  KeyframeDatabase db(100, {});
  db.Add(0, 10, Bow({1, 2, 3, 4}));
  db.Add(0, 11, Bow({1, 2, 3, 9}));
  db.Add(0, 12, Bow({1, 7, 8, 9}));
  db.Add(0, 13, Bow({50, 51}));
  const std::vector<PlaceCandidate> result = db.Query(Bow({1, 2, 3, 4}), AnyCommon());
  EXPECT_EQ(Ids(result), (std::vector<frame_t>{10, 11, 12}));
  EXPECT_NEAR(result[0].score, 1.0, 1e-6);
  EXPECT_NEAR(result[1].score, ScoreL1(Bow({1, 2, 3, 4}), Bow({1, 2, 3, 9})), 1e-6);
  EXPECT_EQ(result[1].common_words, 3);
  EXPECT_EQ(result[0].map_id, 0);
}

TEST(KeyframeDatabaseTest, FewCommonWordsAreDroppedBeforeScoring) {
  KeyframeDatabase db(100, {});
  db.Add(0, 10, Bow({1, 2, 3, 4, 5}));
  db.Add(0, 11, Bow({1, 2, 3, 4, 9}));
  db.Add(0, 12, Bow({1, 2, 7, 8, 9}));
  PlaceQuery query;  // 0.8 of the best keyframe's 5 common words: 4.
  EXPECT_EQ(Ids(db.Query(Bow({1, 2, 3, 4, 5}), query)), (std::vector<frame_t>{10, 11}));
  query.max_results = 1;
  EXPECT_EQ(Ids(db.Query(Bow({1, 2, 3, 4, 5}), query)), (std::vector<frame_t>{10}));
}

TEST(KeyframeDatabaseTest, QueriesOneMapOrExcludeKeyframes) {
  KeyframeDatabase db(100, {});
  db.Add(0, 10, Bow({1, 2, 3}));
  db.Add(1, 20, Bow({1, 2, 3}));
  db.Add(1, 21, Bow({1, 2, 4}));
  PlaceQuery query = AnyCommon();
  query.map_id = 1;
  EXPECT_EQ(Ids(db.Query(Bow({1, 2, 3}), query)), (std::vector<frame_t>{20, 21}));
  query.exclude = {20};
  EXPECT_EQ(Ids(db.Query(Bow({1, 2, 3}), query)), (std::vector<frame_t>{21}));
  // The excluded keyframe does not raise the common-word bar either.
  query.min_common_words_ratio = 1.0;
  EXPECT_EQ(Ids(db.Query(Bow({1, 2, 3}), query)), (std::vector<frame_t>{21}));
  db.MoveMap(0, 1);
  query.exclude.clear();
  query.min_common_words_ratio = 0;
  EXPECT_EQ(Ids(db.Query(Bow({1, 2, 3}), query)), (std::vector<frame_t>{10, 20, 21}));
}

TEST(KeyframeDatabaseTest, QueriesEveryMapButOne) {
  KeyframeDatabase db(100, {});
  db.Add(0, 10, Bow({1, 2, 3}));
  db.Add(1, 20, Bow({1, 2, 3}));
  db.Add(2, 30, Bow({1, 2, 4}));
  PlaceQuery query = AnyCommon();
  query.exclude_map_id = 1;
  EXPECT_EQ(Ids(db.Query(Bow({1, 2, 3}), query)), (std::vector<frame_t>{10, 30}));
  query.map_id = 1;  // Both: nothing is left.
  EXPECT_TRUE(db.Query(Bow({1, 2, 3}), query).empty());
}

TEST(KeyframeDatabaseTest, ErasedKeyframesAreNotFoundAndTheirSlotIsReused) {
  KeyframeDatabase db(100, {});
  db.Add(0, 10, Bow({1, 2}));
  db.Add(0, 11, Bow({1, 3}));
  db.Erase(10);
  db.Erase(99);  // Unknown: nothing happens.
  EXPECT_FALSE(db.Contains(10));
  EXPECT_EQ(db.size(), 1u);
  EXPECT_EQ(Ids(db.Query(Bow({1, 2}), AnyCommon())), (std::vector<frame_t>{11}));
  db.Add(0, 12, Bow({2, 5}));
  EXPECT_EQ(Ids(db.Query(Bow({2, 5}), AnyCommon())), (std::vector<frame_t>{12}));
  // Adding a keyframe again replaces it.
  db.Add(0, 12, Bow({7}));
  EXPECT_TRUE(db.Query(Bow({2, 5}), AnyCommon()).empty());
  EXPECT_EQ(db.BowOf(12).entries.size(), 1u);
}

TEST(KeyframeDatabaseTest, WordsInTooManyKeyframesAreSkipped) {
  KeyframeDatabaseOptions options;
  options.max_postings_per_word = 2;
  KeyframeDatabase db(100, options);
  db.Add(0, 10, Bow({1, 5}));
  db.Add(0, 11, Bow({1, 6}));
  db.Add(0, 12, Bow({1, 7}));
  PlaceQueryStats stats;
  EXPECT_EQ(Ids(db.Query(Bow({1, 6}), AnyCommon(), &stats)), (std::vector<frame_t>{11}));
  EXPECT_EQ(stats.words, 2);
  EXPECT_EQ(stats.skipped_words, 1);
  EXPECT_EQ(stats.postings, 1);
  EXPECT_EQ(stats.candidates, 1);
  // The result's score is over all its words, the stop word included.
  const std::vector<PlaceCandidate> result = db.Query(Bow({1, 6}), AnyCommon());
  ASSERT_EQ(result.size(), 1u);
  EXPECT_NEAR(result[0].score, 1.0, 1e-6);
}

// Keyframes 1-3 covisible (one place), 7 alone: the place wins although 7
// scores highest alone, and its best keyframe stands for it.
TEST(CandidateGroupsTest, APlaceSeenBySeveralKeyframesBeatsOneKeyframe) {
  Map map(0);
  for (point3d_t p = 0; p < 10; ++p) {
    MapPoint point;
    point.id = p;
    map.AddPoint(point);
  }
  for (frame_t id : {1, 2, 3, 7}) {
    Keyframe kf;
    kf.frame_id = id;
    auto features = std::make_shared<FrameFeatures>();
    features->keypoints.resize(3);
    features->descriptors.resize(3 * kDescriptorBytes);
    kf.features = features;
    if (id == 7) {
      kf.point_ids = {7, 8, 9};
    } else {
      kf.point_ids = {0, 1, 2};
    }
    map.AddKeyframe(kf);
  }
  const std::vector<PlaceCandidate> scored = {
      {0, 7, 5, 0.4}, {0, 2, 5, 0.3}, {0, 1, 5, 0.2}, {0, 3, 5, 0.1}};
  CandidateGroupOptions options;
  EXPECT_EQ(BestOfCovisibilityGroups(scored, map, options), (std::vector<frame_t>{2}));
  options.min_ratio = 0.5;  // 7's group (0.4) reaches half of the place's 0.6.
  EXPECT_EQ(BestOfCovisibilityGroups(scored, map, options), (std::vector<frame_t>{2, 7}));
  options.max_candidates = 1;
  EXPECT_EQ(BestOfCovisibilityGroups(scored, map, options), (std::vector<frame_t>{2}));
}

}  // namespace
}  // namespace slamdb
