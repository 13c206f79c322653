// Place recognition with the shipped vocabulary on the real sequences
// (skipped without ../shared/data): keyframes every 10th frame, queries the
// frames halfway between; the best keyframe of a query must be one of its two
// temporal neighbours (place_bench prints the same figures).
#include <gtest/gtest.h>

#include <filesystem>

#include "features/orb_extractor.h"
#include "io/dataset.h"
#include "io/image.h"
#include "place/keyframe_database.h"
#include "place/shipped_vocabulary.h"
#include "test_paths.h"

namespace slamdb {
namespace {

// Share of queries whose best keyframe is a temporal neighbour; -1 when the
// sequence is absent.
double NeighbourRecognitionRate(const std::string& name, int max_frames) {
  const std::string dir = std::string(SLAMDB_SHARED_DATA_DIR) + "/" + name;
  if (!std::filesystem::exists(dir)) return -1;
  const Dataset dataset = OpenDataset(dir);
  const Vocabulary& vocabulary = ShippedVocabulary();
  const OrbExtractor extractor(OrbOptions{});
  std::vector<BowVector> bows;
  for (size_t i = 0; i < dataset.frames.size() && static_cast<int>(i) < max_frames; ++i) {
    cv::Mat grey;
    std::string error;
    EXPECT_TRUE(ReadGreyImage(dataset.ImagePath(i), &grey, &error)) << error;
    std::vector<Keypoint> keypoints;
    std::vector<uint8_t> descriptors;
    extractor.Extract(grey, dataset.camera->camera, &keypoints, &descriptors);
    bows.emplace_back();
    vocabulary.Transform(descriptors.data(), keypoints.size(), 2, &bows.back(), nullptr);
  }
  KeyframeDatabase db(vocabulary.NumWords(), {});
  const int n = static_cast<int>(bows.size());
  for (int i = 0; i < n; i += 10) db.Add(0, i, bows[i]);
  int queries = 0, hits = 0;
  for (int i = 5; i < n; i += 10) {
    PlaceQuery query;
    query.max_results = 1;
    const std::vector<PlaceCandidate> best = db.Query(bows[i], query);
    ++queries;
    if (!best.empty() && std::abs(best[0].frame_id - i) <= 5) ++hits;
  }
  return static_cast<double>(hits) / queries;
}

TEST(PlaceRecognitionRealTest, NeighbouringViewsOfVamrDeskAreRecognized) {
  const double rate = NeighbourRecognitionRate("vamr_desk", 736);
  if (rate < 0) GTEST_SKIP() << "vamr_desk not found";
  // Measured 0.93 (69 of 74); a random keyframe would be right 2.7% of the time.
  EXPECT_GE(rate, 0.85);
}

TEST(PlaceRecognitionRealTest, NeighbouringViewsOfKittiAreRecognized) {
  const double rate = NeighbourRecognitionRate("kitti00_200", 200);
  if (rate < 0) GTEST_SKIP() << "kitti00_200 not found";
  // Measured 0.95 (19 of 20); random 10%.
  EXPECT_GE(rate, 0.85);
}

}  // namespace
}  // namespace slamdb
