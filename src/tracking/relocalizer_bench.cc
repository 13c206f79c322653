// Relocalization cost as the map grows: exhaustive matching against every
// map point against place recognition (the shipped vocabulary's keyframe
// database), on synthetic maps (tracking_test_util.h) of 10, 100 and 1,000
// keyframes.
//
//   relocalizer_bench [--queries Q=20] [--max-keyframes K=1000]
//
// The map is a row of places 100 m apart, each a world of 1,500 random
// points with 5 keyframes; queries are new views of random places. Prints per
// map size and method: the mean and max time of Relocalize, its success rate,
// and whether the pose is at the right place (within 5 cm); for place
// recognition also the one-off indexing of the map's keyframes (on the first
// relocalization in a map snapshot).
#include <cstdio>
#include <cstdlib>
#include <string>

#include "place/shipped_vocabulary.h"
#include "tracking/relocalizer.h"
#include "tracking/tracking_test_util.h"
#include "util/timer.h"

namespace slamdb {
namespace {

constexpr int kPointsPerPlace = 1500;
constexpr int kKeyframesPerPlace = 5;

struct World {
  test::SyntheticWorld all;
  std::vector<test::SyntheticWorld> places;
};

test::SyntheticWorld PlaceWorld(int place) {
  test::SyntheticWorld world = test::MakeWorld(kPointsPerPlace, 1000 + place);
  for (auto& p : world.points) p.x() += 100.0 * place;
  return world;
}

// A view of `place` rendered from its own world, point indices made global.
test::SyntheticFrame View(const World& world, int place, double dx, double yaw,
                          frame_t id) {
  test::SyntheticFrame f = test::RenderFrame(
      world.places[place], test::LookingForward({100.0 * place + dx, 0, 0}, yaw),
      id, static_cast<double>(id));
  for (int& p : f.point_of_keypoint) {
    if (p >= 0) p += place * kPointsPerPlace;
  }
  return f;
}

void Append(const test::SyntheticWorld& from, test::SyntheticWorld* to) {
  to->points.insert(to->points.end(), from.points.begin(), from.points.end());
  to->descriptors.insert(to->descriptors.end(), from.descriptors.begin(), from.descriptors.end());
  to->angles_deg.insert(to->angles_deg.end(), from.angles_deg.begin(), from.angles_deg.end());
  to->octave_distance.insert(to->octave_distance.end(), from.octave_distance.begin(),
                             from.octave_distance.end());
}

void Run(int num_keyframes, int num_queries) {
  const int num_places = num_keyframes / kKeyframesPerPlace;
  World world;
  std::vector<test::SyntheticFrame> keyframes;
  for (int p = 0; p < num_places; ++p) {
    world.places.push_back(PlaceWorld(p));
    Append(world.places.back(), &world.all);
    for (int k = 0; k < kKeyframesPerPlace; ++k) {
      keyframes.push_back(View(world, p, 0.3 * k, -2.0 * k, p * 100 + k));
    }
  }
  const MapSnapshot map =
      std::make_shared<const Map>(test::GroundTruthMap(world.all, keyframes));
  const TrackingCamera camera(test::TestCamera(), test::TestScaleFactors());
  for (bool place_recognition : {false, true}) {
    RelocalizerOptions options;
    if (place_recognition) {
      options.vocabulary = std::shared_ptr<const Vocabulary>(
          &ShippedVocabulary(), [](const Vocabulary*) {});
    }
    Relocalizer relocalizer(options);
    double index_ms = 0, total_ms = 0, max_ms = 0;
    int successes = 0, right = 0;
    for (int q = -1; q < num_queries; ++q) {
      const int place = q < 0 ? 0 : (q * 7919) % num_places;
      const test::SyntheticFrame f = View(world, place, 0.5, 3.0, 1000000 + q);
      TrackedFrame frame = TrackedFrame::FromFrame(f.frame);
      const Timer timer;
      const RelocalizationResult result = relocalizer.Relocalize(
          map, camera, LocalMapOptions(), PoseOptimizationOptions(), std::nullopt, &frame);
      const double ms = timer.ElapsedMs();
      if (q < 0) {  // The first: indexes the map (or caches its descriptors).
        index_ms = ms;
        continue;
      }
      total_ms += ms;
      max_ms = std::max(max_ms, ms);
      if (!result.success) continue;
      ++successes;
      const double error = (frame.cam_from_world.Inverse().translation -
                            f.cam_from_world.Inverse().translation).norm();
      if (error < 0.05) ++right;
    }
    std::printf("%9d %9zu %-18s %10.2f %10.2f %10.1f %8d/%d %8d/%d\n",
                num_keyframes, map->NumPoints(),
                place_recognition ? "place_recognition" : "exhaustive", index_ms,
                total_ms / num_queries, max_ms, successes, num_queries, right,
                num_queries);
    std::fflush(stdout);
  }
}

}  // namespace
}  // namespace slamdb

int main(int argc, char** argv) {
  int queries = 20, max_keyframes = 1000;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string arg = argv[i];
    if (arg == "--queries") {
      queries = std::max(1, std::atoi(argv[i + 1]));
    } else if (arg == "--max-keyframes") {
      max_keyframes = std::atoi(argv[i + 1]);
    } else {
      std::fprintf(stderr, "usage: relocalizer_bench [--queries Q] [--max-keyframes K]\n");
      return 2;
    }
  }
  std::printf("%9s %9s %-18s %10s %10s %10s %10s %10s\n", "keyframes", "points",
              "method", "first_ms", "mean_ms", "max_ms", "success", "right");
  for (int k = 10; k <= max_keyframes; k *= 10) slamdb::Run(k, queries);
  return 0;
}
