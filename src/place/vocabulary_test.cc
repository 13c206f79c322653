#include "place/vocabulary.h"

#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <set>

#include "place/shipped_vocabulary.h"
#include "temp_dir_test.h"
#include "test_paths.h"
#include "util/check.h"

namespace slamdb {
namespace {

// `clusters` random descriptors and `per_cluster` copies of each with
// `flips` random bits flipped; copy j of every cluster is in image j.
struct ClusteredSet {
  std::vector<uint8_t> descriptors;
  std::vector<int> cluster_of;
  std::vector<int> image_of;
  int num_images = 0;
};

ClusteredSet MakeClusters(int clusters, int per_cluster, int flips,
                          uint32_t seed) {
  std::mt19937 rng(seed);
  ClusteredSet set;
  set.num_images = per_cluster;
  for (int c = 0; c < clusters; ++c) {
    std::vector<uint8_t> centre(kDescriptorBytes);
    for (auto& b : centre) b = static_cast<uint8_t>(rng());
    for (int j = 0; j < per_cluster; ++j) {
      std::vector<uint8_t> d = centre;
      for (int f = 0; f < flips; ++f) {
        const int bit = rng() % (kDescriptorBytes * 8);
        d[bit / 8] ^= uint8_t(1u << (bit % 8));
      }
      set.descriptors.insert(set.descriptors.end(), d.begin(), d.end());
      set.cluster_of.push_back(c);
      set.image_of.push_back(j);
    }
  }
  return set;
}

VocabularyOptions Options(int branching, int levels) {
  VocabularyOptions options;
  options.branching = branching;
  options.levels = levels;
  return options;
}

TEST(VocabularyTest, SeparatedClustersBecomeOneWordEach) {
  const ClusteredSet set = MakeClusters(8, 40, 12, 1);
  const Vocabulary vocabulary =
      Vocabulary::Train(set.descriptors, set.image_of, set.num_images, Options(8, 1));
  ASSERT_EQ(vocabulary.NumWords(), 8);
  std::vector<int> word_of_cluster(8, -1);
  for (size_t i = 0; i < set.cluster_of.size(); ++i) {
    const int word = static_cast<int>(vocabulary.WordOf(&set.descriptors[i * kDescriptorBytes]));
    int& expected = word_of_cluster[set.cluster_of[i]];
    if (expected < 0) expected = word;
    EXPECT_EQ(word, expected) << "descriptor " << i;
  }
  EXPECT_EQ(std::set<int>(word_of_cluster.begin(), word_of_cluster.end()).size(), 8u);
}

TEST(VocabularyTest, DeeperTreesSplitClustersIntoMoreWords) {
  const ClusteredSet set = MakeClusters(8, 40, 40, 2);
  const Vocabulary vocabulary =
      Vocabulary::Train(set.descriptors, set.image_of, set.num_images, Options(4, 3));
  EXPECT_GT(vocabulary.NumWords(), 16);
  EXPECT_LE(vocabulary.NumWords(), 64);
  EXPECT_EQ(vocabulary.levels(), 3);
}

TEST(VocabularyTest, WeightsAreInverseDocumentFrequencies) {
  // Cluster 0 in every image, cluster 1 in image 0 only.
  ClusteredSet set = MakeClusters(2, 10, 0, 3);
  for (int j = 0; j < 10; ++j) set.image_of[10 + j] = 0;
  const Vocabulary vocabulary =
      Vocabulary::Train(set.descriptors, set.image_of, 10, Options(2, 1));
  ASSERT_EQ(vocabulary.NumWords(), 2);
  const word_t common = vocabulary.WordOf(&set.descriptors[0]);
  const word_t rare = vocabulary.WordOf(&set.descriptors[10 * kDescriptorBytes]);
  EXPECT_FLOAT_EQ(vocabulary.WordWeight(common), 0.0f);
  EXPECT_NEAR(vocabulary.WordWeight(rare), std::log(10.0), 1e-6);
  // A word with weight 0 is left out of BoW vectors.
  BowVector bow;
  vocabulary.Transform(set.descriptors.data(), 20, 0, &bow, nullptr);
  ASSERT_EQ(bow.size(), 1u);
  EXPECT_EQ(bow.entries[0].first, rare);
  EXPECT_FLOAT_EQ(bow.entries[0].second, 1.0f);
}

TEST(VocabularyTest, TransformScoresItselfOneAndOtherPlacesLow) {
  const ClusteredSet set = MakeClusters(16, 30, 12, 4);
  const Vocabulary vocabulary =
      Vocabulary::Train(set.descriptors, set.image_of, set.num_images, Options(4, 2));
  // "Frames": descriptors of clusters 0-7 and of clusters 8-15.
  const size_t half = 8 * 30;
  BowVector a, a2, b;
  FeatureVector features;
  vocabulary.Transform(set.descriptors.data(), half, 1, &a, &features);
  vocabulary.Transform(set.descriptors.data(), half, 1, &a2, nullptr);
  vocabulary.Transform(set.descriptors.data() + half * kDescriptorBytes, half, 1, &b, nullptr);
  double sum = 0;
  for (const auto& e : a.entries) sum += e.second;
  EXPECT_NEAR(sum, 1.0, 1e-5);
  EXPECT_NEAR(ScoreL1(a, a2), 1.0, 1e-5);
  EXPECT_LT(ScoreL1(a, b), 0.05);
  // Every keypoint index appears once in the feature vector, under at most
  // branching^(levels - 1) nodes.
  std::vector<int> seen;
  for (const auto& [node, indices] : features.entries) {
    seen.insert(seen.end(), indices.begin(), indices.end());
  }
  std::sort(seen.begin(), seen.end());
  ASSERT_EQ(seen.size(), half);
  for (size_t i = 0; i < half; ++i) EXPECT_EQ(seen[i], static_cast<int>(i));
  EXPECT_LE(features.entries.size(), 4u);
}

TEST(VocabularyTest, TrainingIsDeterministic) {
  const ClusteredSet set = MakeClusters(12, 20, 30, 5);
  const Vocabulary a =
      Vocabulary::Train(set.descriptors, set.image_of, set.num_images, Options(5, 2));
  const Vocabulary b =
      Vocabulary::Train(set.descriptors, set.image_of, set.num_images, Options(5, 2));
  EXPECT_EQ(a.ToBytes(), b.ToBytes());
}

TEST(VocabularyTest, RejectsEmptyOrInconsistentInput) {
  EXPECT_THROW(Vocabulary::Train({}, {}, 1, Options(4, 2)), std::invalid_argument);
  const ClusteredSet set = MakeClusters(2, 3, 0, 6);
  EXPECT_THROW(Vocabulary::Train(set.descriptors, {0}, 3, Options(4, 2)),
               std::invalid_argument);
  EXPECT_THROW(Vocabulary::Train(set.descriptors, set.image_of, 3, Options(1, 2)),
               std::invalid_argument);
}

class VocabularyFileTest : public TempDirTest {
 protected:
  VocabularyFileTest() : TempDirTest("slamdb_vocabulary_test") {}

  Vocabulary Trained() const {
    const ClusteredSet set = MakeClusters(12, 20, 30, 7);
    return Vocabulary::Train(set.descriptors, set.image_of, set.num_images, Options(4, 3));
  }
  void WriteBytes(const std::string& path, const std::vector<uint8_t>& bytes) const {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  }
  // The message of the InputError Load throws ("" when it does not throw).
  std::string LoadError(const std::string& path) const {
    try {
      Vocabulary::Load(path);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
};

TEST_F(VocabularyFileTest, SaveAndLoadRoundTrip) {
  const Vocabulary vocabulary = Trained();
  const std::string path = Path("v.bin");
  vocabulary.Save(path);
  const Vocabulary loaded = Vocabulary::Load(path);
  EXPECT_EQ(loaded.ToBytes(), vocabulary.ToBytes());
  EXPECT_EQ(loaded.NumWords(), vocabulary.NumWords());
  EXPECT_EQ(loaded.branching(), 4);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
}

TEST_F(VocabularyFileTest, DamagedFilesAreRefusedWithTheirName) {
  const std::vector<uint8_t> bytes = Trained().ToBytes();
  const std::string missing = Path("missing.bin");
  EXPECT_NE(LoadError(missing).find(missing), std::string::npos);

  std::vector<uint8_t> flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x10;
  WriteBytes(Path("flipped.bin"), flipped);
  const std::string flipped_error = LoadError(Path("flipped.bin"));
  EXPECT_NE(flipped_error.find(Path("flipped.bin")), std::string::npos);
  EXPECT_FALSE(flipped_error.empty());

  WriteBytes(Path("short.bin"), std::vector<uint8_t>(bytes.begin(), bytes.end() - 9));
  EXPECT_NE(LoadError(Path("short.bin")).find("truncated"), std::string::npos);

  std::vector<uint8_t> foreign = bytes;
  foreign[0] = 'X';
  WriteBytes(Path("foreign.bin"), foreign);
  EXPECT_NE(LoadError(Path("foreign.bin")).find("not a slamdb vocabulary"),
            std::string::npos);

  std::vector<uint8_t> longer = bytes;
  longer.push_back(0);
  WriteBytes(Path("longer.bin"), longer);
  EXPECT_NE(LoadError(Path("longer.bin")).find("trailing"), std::string::npos);
}

TEST(ShippedVocabularyTest, IsTheFileInData) {
  const Vocabulary& shipped = ShippedVocabulary();
  EXPECT_EQ(shipped.branching(), 10);
  EXPECT_EQ(shipped.levels(), 5);
  EXPECT_GT(shipped.NumWords(), 50000);
  const Vocabulary file =
      Vocabulary::Load(std::string(SLAMDB_SOURCE_DIR) + "/data/orb_vocabulary.bin");
  EXPECT_EQ(shipped.ToBytes(), file.ToBytes());
}

}  // namespace
}  // namespace slamdb
