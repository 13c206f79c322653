// Place recognition benchmark: retrieval on real sequences and query cost as
// the keyframe database grows.
//
//   place_bench --vocabulary FILE SEQ_DIR [SEQ_DIR ...] [--features F=1500]
//       [--stop-words N=100] [--step S=10]
//
// Per sequence: the BoW vector of every frame (ORB as the tracker extracts
// it); the keyframes are every S-th frame, the queries the frames halfway
// between (S/2, S + S/2, ...), and a query counts as recognized when its best
// keyframe is one of its two temporal neighbours (frames 10 apart cover
// overlapping views in these sequences; a random pick would hit ~2S/N).
// Also the transform time per frame.
//
// Query cost: databases of 100, 1,000 and 10,000 keyframes made from the
// frames of all the sequences in turn (beyond the first pass, each copy keeps
// a random 70% of the frame's words, so revisits of a place are in the
// database many times: the lists of its words grow with the database, the
// worst case for an inverted file); 300 queries, each another random 70% of
// a real frame's words (a new view of a place in the database): mean and p95
// time, inverted-file entries visited, and the share whose best keyframe is
// a copy of that frame (of the queries whose frame is in the database). --stop-words N skips
// words in more than N keyframes (KeyframeDatabaseOptions).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "features/orb_extractor.h"
#include "io/dataset.h"
#include "io/image.h"
#include "place/keyframe_database.h"
#include "place/vocabulary.h"
#include "util/timer.h"

namespace slamdb {
namespace {

struct SequenceBows {
  std::string name;
  std::vector<BowVector> bows;
  double transform_ms = 0;  // Mean per frame.
};

SequenceBows ComputeBows(const std::string& dir, const Vocabulary& vocabulary,
                         int num_features) {
  const Dataset dataset = OpenDataset(dir);
  if (!dataset.camera) throw std::runtime_error(dir + ": no camera");
  OrbOptions orb;
  orb.num_features = num_features;
  const OrbExtractor extractor(orb);
  SequenceBows out;
  out.name = dir;
  double total_ms = 0;
  for (size_t i = 0; i < dataset.frames.size(); ++i) {
    cv::Mat grey;
    std::string error;
    if (!ReadGreyImage(dataset.ImagePath(i), &grey, &error)) {
      throw std::runtime_error(dataset.ImagePath(i) + ": " + error);
    }
    std::vector<Keypoint> keypoints;
    std::vector<uint8_t> descriptors;
    extractor.Extract(grey, dataset.camera->camera, &keypoints, &descriptors);
    BowVector bow;
    FeatureVector features;
    Timer timer;
    vocabulary.Transform(descriptors.data(), keypoints.size(), 2, &bow, &features);
    total_ms += timer.ElapsedSeconds() * 1e3;
    out.bows.push_back(std::move(bow));
  }
  out.transform_ms = out.bows.empty() ? 0 : total_ms / out.bows.size();
  return out;
}

void Retrieval(const SequenceBows& seq, int num_words, int stop_words,
               int step) {
  KeyframeDatabaseOptions options;
  options.max_postings_per_word = stop_words;
  KeyframeDatabase db(num_words, options);
  const int n = static_cast<int>(seq.bows.size());
  for (int i = 0; i < n; i += step) db.Add(0, i, seq.bows[i]);
  int queries = 0, hits = 0;
  double sum_score = 0;
  for (int i = step / 2; i < n; i += step) {
    PlaceQuery query;
    query.max_results = 1;
    const std::vector<PlaceCandidate> best = db.Query(seq.bows[i], query);
    ++queries;
    if (!best.empty()) {
      sum_score += best[0].score;
      if (std::abs(best[0].frame_id - i) <= step / 2 + step % 2) ++hits;
    }
  }
  std::printf("%s: %d frames, %zu keyframes, %d queries: best keyframe a "
              "neighbour for %d (%.1f%%; random %.1f%%), mean best score %.3f; "
              "transform %.3f ms/frame\n",
              seq.name.c_str(), n, db.size(), queries, hits,
              100.0 * hits / std::max(1, queries),
              100.0 * std::min<size_t>(2, db.size()) / std::max<size_t>(1, db.size()),
              sum_score / std::max(1, queries), seq.transform_ms);
}

BowVector KeepShare(const BowVector& bow, double share, std::mt19937* rng) {
  BowVector out;
  double sum = 0;
  for (const auto& e : bow.entries) {
    if (((*rng)() % 1000) < share * 1000) {
      out.entries.push_back(e);
      sum += e.second;
    }
  }
  for (auto& e : out.entries) e.second = static_cast<float>(e.second / sum);
  return out;
}

void QueryCost(const std::vector<const BowVector*>& frames, int num_words,
               int stop_words) {
  std::printf("query cost (stop words: %s)\n",
              stop_words > 0 ? ("lists over " + std::to_string(stop_words)).c_str()
                             : "none");
  std::printf("%10s %12s %12s %14s %12s %10s\n", "keyframes", "mean_us",
              "p95_us", "postings", "candidates", "found_%");
  for (int size : {100, 1000, 10000}) {
    KeyframeDatabaseOptions options;
    options.max_postings_per_word = stop_words;
    KeyframeDatabase db(num_words, options);
    std::mt19937 rng(size);
    for (int k = 0; k < size; ++k) {
      const BowVector& bow = *frames[k % frames.size()];
      db.Add(0, k, k < static_cast<int>(frames.size()) ? bow : KeepShare(bow, 0.7, &rng));
    }
    std::vector<double> times;
    double postings = 0, candidates = 0;
    int found = 0, in_database = 0;
    const int num_queries = 300;
    std::mt19937 query_rng(size + 1);
    for (int q = 0; q < num_queries; ++q) {
      // Another 70% of a frame's words: a new view of a place in the
      // database; found when the best keyframe is a copy of that frame.
      const size_t source = (q * 7919) % frames.size();
      const BowVector bow = KeepShare(*frames[source], 0.7, &query_rng);
      PlaceQueryStats stats;
      PlaceQuery query;
      query.max_results = 1;
      Timer timer;
      const std::vector<PlaceCandidate> best = db.Query(bow, query, &stats);
      times.push_back(timer.ElapsedSeconds() * 1e6);
      postings += stats.postings;
      candidates += stats.candidates;
      if (source >= static_cast<size_t>(size)) continue;  // Not in it.
      ++in_database;
      if (!best.empty() && static_cast<size_t>(best[0].frame_id) % frames.size() == source) {
        ++found;
      }
    }
    std::sort(times.begin(), times.end());
    double mean = 0;
    for (double t : times) mean += t;
    mean /= times.size();
    std::printf("%10d %12.1f %12.1f %14.0f %12.0f %10.1f\n", size, mean,
                times[times.size() * 95 / 100], postings / num_queries,
                candidates / num_queries, 100.0 * found / std::max(1, in_database));
  }
}

int Main(int argc, char** argv) {
  std::string vocabulary_path;
  std::vector<std::string> dirs;
  int num_features = 1500, step = 10;
  int stop_words = KeyframeDatabaseOptions{}.max_postings_per_word;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--vocabulary" && i + 1 < argc) {
      vocabulary_path = argv[++i];
    } else if (arg == "--features" && i + 1 < argc) {
      num_features = std::atoi(argv[++i]);
    } else if (arg == "--step" && i + 1 < argc) {
      step = std::max(2, std::atoi(argv[++i]));
    } else if (arg == "--stop-words" && i + 1 < argc) {
      stop_words = std::atoi(argv[++i]);
    } else if (arg.rfind("--", 0) == 0) {
      std::fprintf(stderr, "place_bench: unknown option %s\n", arg.c_str());
      return 2;
    } else {
      dirs.push_back(arg);
    }
  }
  if (vocabulary_path.empty() || dirs.empty()) {
    std::fprintf(stderr,
                 "usage: place_bench --vocabulary FILE SEQ_DIR [SEQ_DIR ...] "
                 "[--features F] [--stop-words N] [--step S]\n");
    return 2;
  }
  const Vocabulary vocabulary = Vocabulary::Load(vocabulary_path);
  std::printf("vocabulary %s: %d words, branching %d, %d levels\n",
              vocabulary_path.c_str(), vocabulary.NumWords(),
              vocabulary.branching(), vocabulary.levels());
  std::vector<SequenceBows> sequences;
  for (const std::string& dir : dirs) {
    sequences.push_back(ComputeBows(dir, vocabulary, num_features));
    Retrieval(sequences.back(), vocabulary.NumWords(), stop_words, step);
  }
  std::vector<const BowVector*> frames;
  for (const SequenceBows& seq : sequences) {
    for (const BowVector& bow : seq.bows) frames.push_back(&bow);
  }
  QueryCost(frames, vocabulary.NumWords(), stop_words);
  return 0;
}

}  // namespace
}  // namespace slamdb

int main(int argc, char** argv) {
  try {
    return slamdb::Main(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "place_bench: error: %s\n", e.what());
    return 1;
  }
}
