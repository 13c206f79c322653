#include "features/matcher.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "features/features_test_util.h"
#include "features/orb_extractor.h"
#include "util/check.h"
#include "test_paths.h"

namespace slamdb {
namespace {

using Descriptor = std::array<uint8_t, kDescriptorBytes>;

Descriptor RandomDescriptor(std::mt19937* rng) {
  Descriptor d;
  for (uint8_t& b : d) b = static_cast<uint8_t>((*rng)() >> 24);
  return d;
}

// d with `bits` distinct bits flipped (chosen from rng).
Descriptor FlipBits(Descriptor d, int bits, std::mt19937* rng) {
  std::set<int> flipped;
  while (static_cast<int>(flipped.size()) < bits) {
    flipped.insert(static_cast<int>((*rng)() % (8 * kDescriptorBytes)));
  }
  for (int b : flipped) d[b / 8] ^= static_cast<uint8_t>(1u << (b % 8));
  return d;
}

void Append(const Descriptor& d, std::vector<uint8_t>* blob) {
  blob->insert(blob->end(), d.begin(), d.end());
}

Descriptor Get(const std::vector<uint8_t>& blob, int i) {
  Descriptor d;
  std::copy_n(DescriptorAt(blob, i), kDescriptorBytes, d.begin());
  return d;
}

Keypoint MakeKeypoint(float u, float v, int octave = 0, float angle = 0) {
  Keypoint kp;
  kp.u = kp.raw_u = u;
  kp.v = kp.raw_v = v;
  kp.octave = octave;
  kp.angle_deg = angle;
  return kp;
}

int NaiveHamming(const Descriptor& a, const Descriptor& b) {
  int d = 0;
  for (int i = 0; i < kDescriptorBytes; ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      d += ((a[i] >> bit) & 1) != ((b[i] >> bit) & 1);
    }
  }
  return d;
}

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// How many flow vectors lie within `radius` of the median flow.
int NearMedianFlow(const std::vector<double>& flow_u,
                   const std::vector<double>& flow_v, double radius) {
  const double mu = Median(flow_u), mv = Median(flow_v);
  int near = 0;
  for (size_t k = 0; k < flow_u.size(); ++k) {
    if (std::hypot(flow_u[k] - mu, flow_v[k] - mv) < radius) ++near;
  }
  return near;
}

TEST(MatcherOptionsTest, DefaultsAreOrbSlamsAndChecked) {
  EXPECT_TRUE(InitializationMatchOptions().Check());
  EXPECT_TRUE(ProjectionMatchOptions().Check());
  EXPECT_TRUE(DescriptorMatchOptions().Check());
  EXPECT_EQ(InitializationMatchOptions().max_distance, 50);
  EXPECT_EQ(ProjectionMatchOptions().max_distance, 100);
  EXPECT_EQ(InitializationMatchOptions().histogram_bins, 30);
  InitializationMatchOptions init;
  init.nn_ratio = 1.5;
  EXPECT_FALSE(init.Check());
  ProjectionMatchOptions projection;
  projection.radius_factor = 0;
  EXPECT_FALSE(projection.Check());
  DescriptorMatchOptions brute;
  brute.max_distance = -1;
  EXPECT_FALSE(brute.Check());
  std::vector<int> out;
  EXPECT_THROW(SearchForInitialization({}, {}, {}, {}, init, &out),
               CheckError);
  // A grid over other keypoints, and a truncated descriptor blob.
  const std::vector<Keypoint> keypoints(2);
  const std::vector<uint8_t> descriptors(2 * kDescriptorBytes);
  EXPECT_THROW(SearchByProjection({}, keypoints, descriptors, KeypointGrid(),
                                  ProjectionMatchOptions(), &out),
               CheckError);
  EXPECT_THROW(MatchDescriptors(std::vector<uint8_t>(33), descriptors,
                                DescriptorMatchOptions()),
               CheckError);
}

TEST(HammingDistanceTest, AgreesWithNaiveBitCount) {
  std::mt19937 rng(1);
  for (int i = 0; i < 2000; ++i) {
    const Descriptor a = RandomDescriptor(&rng);
    const Descriptor b = i % 2 ? RandomDescriptor(&rng)
                               : FlipBits(a, static_cast<int>(rng() % 257), &rng);
    ASSERT_EQ(HammingDistance(a.data(), b.data()), NaiveHamming(a, b));
  }
  Descriptor zeros{}, ones;
  ones.fill(0xff);
  EXPECT_EQ(HammingDistance(zeros.data(), zeros.data()), 0);
  EXPECT_EQ(HammingDistance(zeros.data(), ones.data()), 256);
  // Unaligned input is fine.
  std::vector<uint8_t> buffer(2 * kDescriptorBytes + 1, 0);
  buffer[1] = 0x0f;
  EXPECT_EQ(HammingDistance(buffer.data() + 1, zeros.data()), 4);
}

TEST(RotationConsistencyTest, KeepsTheDominantBins) {
  // 17 votes at 10 degrees (bin 0), one each in three other bins: all three
  // are below a tenth of the winner and go.
  std::vector<float> rotation(17, 10.f);
  rotation.push_back(100.f);
  rotation.push_back(190.f);
  rotation.push_back(280.f);
  std::vector<bool> mask = RotationConsistencyMask(rotation);
  for (int i = 0; i < 17; ++i) EXPECT_TRUE(mask[i]);
  for (int i = 17; i < 20; ++i) EXPECT_FALSE(mask[i]);

  // Second and third bins above a tenth are kept; a fourth never is; angles
  // wrap (-350 == 10, 370 == 10).
  rotation = {-350.f, 370.f, 10.f, 10.f, 10.f, 10.f, 10.f, 10.f, 10.f, 10.f,
              25.f,   25.f,  200.f, 200.f, 300.f};
  mask = RotationConsistencyMask(rotation);
  const std::vector<bool> expected = {true, true, true, true, true,
                                      true, true, true, true, true,
                                      true, true, true, true, false};
  EXPECT_EQ(mask, expected);
  EXPECT_TRUE(RotationConsistencyMask({}).empty());
}

TEST(SearchForInitializationTest, FindsPlantedMatchesWithinTheWindow) {
  std::mt19937 rng(3);
  std::vector<Keypoint> ref, cur;
  std::vector<uint8_t> ref_d, cur_d;
  // 40 true correspondences moved by (6, -4) with a few bits flipped, the
  // last 5 of them moved 150 px instead: outside the 100 px window.
  for (int i = 0; i < 40; ++i) {
    const float u = 50.f + 15.f * (i % 10), v = 50.f + 60.f * (i / 10);
    const Descriptor d = RandomDescriptor(&rng);
    ref.push_back(MakeKeypoint(u, v, 0, 30.f));
    Append(d, &ref_d);
    const float move = i >= 35 ? 150.f : 6.f;
    cur.push_back(MakeKeypoint(u + move, v - 4.f, 0, 20.f));
    Append(FlipBits(d, 10, &rng), &cur_d);
  }
  // Unrelated keypoints everywhere.
  for (int i = 0; i < 200; ++i) {
    cur.push_back(MakeKeypoint(static_cast<float>(rng() % 640),
                               static_cast<float>(rng() % 480)));
    Append(RandomDescriptor(&rng), &cur_d);
  }
  std::vector<int> ref_to_cur;
  const int n = SearchForInitialization(ref, ref_d, cur, cur_d,
                                        InitializationMatchOptions(),
                                        &ref_to_cur);
  EXPECT_EQ(n, 35);
  ASSERT_EQ(ref_to_cur.size(), 40u);
  for (int i = 0; i < 40; ++i) EXPECT_EQ(ref_to_cur[i], i < 35 ? i : -1);

  // A window centre moved onto the far ones finds them too.
  std::vector<Eigen::Vector2d> centers;
  for (const Keypoint& kp : ref) centers.emplace_back(kp.u + 150, kp.v);
  EXPECT_EQ(SearchForInitialization(ref, ref_d, cur, cur_d,
                                    InitializationMatchOptions(), &ref_to_cur,
                                    &centers),
            5);
  for (int i = 35; i < 40; ++i) EXPECT_EQ(ref_to_cur[i], i);

  // A threshold below the 10 flipped bits rejects every match.
  InitializationMatchOptions strict;
  strict.max_distance = 5;
  EXPECT_EQ(SearchForInitialization(ref, ref_d, cur, cur_d, strict,
                                    &ref_to_cur),
            0);
}

TEST(SearchForInitializationTest, OctaveRatioUniquenessAndOrientation) {
  std::mt19937 rng(4);
  const Descriptor a = RandomDescriptor(&rng);
  const Descriptor b = RandomDescriptor(&rng);
  std::vector<Keypoint> ref = {MakeKeypoint(100, 100, 0), MakeKeypoint(300, 100, 0),
                               MakeKeypoint(120, 100, 0), MakeKeypoint(500, 300, 1)};
  std::vector<uint8_t> ref_d;
  Append(a, &ref_d);                    // 0: a clear match at (105, 100).
  Append(b, &ref_d);                    // 1: two equally good candidates.
  Append(FlipBits(a, 20, &rng), &ref_d);  // 2: wants 0's keypoint, farther.
  Append(a, &ref_d);                    // 3: octave 1, skipped.
  std::vector<Keypoint> cur = {MakeKeypoint(105, 100, 0),
                               MakeKeypoint(305, 100, 0),
                               MakeKeypoint(295, 100, 0),
                               MakeKeypoint(500, 300, 1)};
  std::vector<uint8_t> cur_d;
  Append(a, &cur_d);
  Append(FlipBits(b, 3, &rng), &cur_d);
  Append(FlipBits(b, 3, &rng), &cur_d);
  Append(a, &cur_d);
  InitializationMatchOptions options;
  options.check_orientation = false;
  std::vector<int> ref_to_cur;
  EXPECT_EQ(SearchForInitialization(ref, ref_d, cur, cur_d, options,
                                    &ref_to_cur),
            1);
  EXPECT_EQ(ref_to_cur, (std::vector<int>{0, -1, -1, -1}));
  // All octaves: 3 matches its twin at octave 1.
  options.max_octave = -1;
  SearchForInitialization(ref, ref_d, cur, cur_d, options, &ref_to_cur);
  EXPECT_EQ(ref_to_cur, (std::vector<int>{0, -1, -1, 3}));
  // Without the ratio test the tie goes to the lower index.
  options.nn_ratio = 1.0;
  SearchForInitialization(ref, ref_d, cur, cur_d, options, &ref_to_cur);
  EXPECT_EQ(ref_to_cur, (std::vector<int>{0, -1, -1, 3}))
      << "1 < 1 * 1 fails: an exact tie never passes";

  // Orientation: 17 consistent matches (+10 degrees) and 3 with odd
  // rotations are found; the check removes the 3.
  ref.clear();
  cur.clear();
  ref_d.clear();
  cur_d.clear();
  for (int i = 0; i < 20; ++i) {
    const Descriptor d = RandomDescriptor(&rng);
    ref.push_back(MakeKeypoint(30.f * i, 50.f, 0, 40.f));
    cur.push_back(MakeKeypoint(30.f * i + 2, 50.f, 0,
                               i < 17 ? 30.f : 30.f - 90.f * (i - 16)));
    Append(d, &ref_d);
    Append(d, &cur_d);
  }
  InitializationMatchOptions no_check;
  no_check.check_orientation = false;
  EXPECT_EQ(SearchForInitialization(ref, ref_d, cur, cur_d, no_check,
                                    &ref_to_cur),
            20);
  EXPECT_EQ(SearchForInitialization(ref, ref_d, cur, cur_d,
                                    InitializationMatchOptions(), &ref_to_cur),
            17);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(ref_to_cur[i], i < 17 ? i : -1);
}

TEST(SearchForInitializationTest, ShiftedSyntheticImageGivesTheShift) {
  const cv::Mat big = test::SyntheticTexture(700, 500, 21);
  const int dx = 7, dy = 4;
  const cv::Mat ref_image = big(cv::Rect(dx, dy, 640, 480)).clone();
  const cv::Mat cur_image = big(cv::Rect(0, 0, 640, 480)).clone();
  const Camera camera = test::PinholeCamera(640, 480);
  const OrbExtractor extractor{OrbOptions()};
  std::vector<Keypoint> ref, cur;
  std::vector<uint8_t> ref_d, cur_d;
  extractor.Extract(ref_image, camera, &ref, &ref_d);
  extractor.Extract(cur_image, camera, &cur, &cur_d);
  std::vector<int> ref_to_cur;
  const int n = SearchForInitialization(ref, ref_d, cur, cur_d,
                                        InitializationMatchOptions(),
                                        &ref_to_cur);
  EXPECT_GT(n, 150);
  int exact = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    const int c = ref_to_cur[i];
    if (c < 0) continue;
    if (std::abs(cur[c].u - ref[i].u - dx) < 1e-3 &&
        std::abs(cur[c].v - ref[i].v - dy) < 1e-3) {
      ++exact;
    }
  }
  EXPECT_GE(exact, n * 0.98) << exact << " of " << n;
}

TEST(SearchForInitializationTest, ConsecutiveRealFramesGiveAConsistentFlow) {
  const std::string dir = test::VamrDeskDir();
  if (dir.empty()) GTEST_SKIP() << "no shared data at " << SLAMDB_SHARED_DATA_DIR;
  const Camera camera = test::ReadCameraYaml(dir + "/camera.yaml");
  const OrbExtractor extractor{OrbOptions()};
  for (int frame : {1, 300}) {
    std::vector<Keypoint> ref, cur;
    std::vector<uint8_t> ref_d, cur_d;
    extractor.Extract(test::ReadVamrDeskFrame(dir, frame), camera, &ref,
                      &ref_d);
    extractor.Extract(test::ReadVamrDeskFrame(dir, frame + 1), camera, &cur,
                      &cur_d);
    std::vector<int> ref_to_cur;
    const int n = SearchForInitialization(ref, ref_d, cur, cur_d,
                                          InitializationMatchOptions(),
                                          &ref_to_cur);
    EXPECT_GT(n, 120) << "frame " << frame;
    std::vector<double> flow_u, flow_v;
    for (size_t i = 0; i < ref.size(); ++i) {
      const int c = ref_to_cur[i];
      if (c < 0) continue;
      flow_u.push_back(cur[c].u - ref[i].u);
      flow_v.push_back(cur[c].v - ref[i].v);
    }
    // A hand-held camera at 30 Hz: a small, nearly uniform flow. The
    // checkerboard's identical corners 45 px apart catch some matches of a
    // 100 px window (ORB-SLAM's initializer removes them by RANSAC).
    EXPECT_LT(std::hypot(Median(flow_u), Median(flow_v)), 15.0)
        << "frame " << frame;
    EXPECT_GT(NearMedianFlow(flow_u, flow_v, 5.0), 0.7 * n)
        << "frame " << frame;

    // A window smaller than the checker spacing leaves few outliers.
    InitializationMatchOptions narrow;
    narrow.window_radius = 20;
    const int n_narrow = SearchForInitialization(ref, ref_d, cur, cur_d,
                                                 narrow, &ref_to_cur);
    EXPECT_GT(n_narrow, 120) << "frame " << frame;
    flow_u.clear();
    flow_v.clear();
    for (size_t i = 0; i < ref.size(); ++i) {
      const int c = ref_to_cur[i];
      if (c < 0) continue;
      EXPECT_LE(std::hypot(cur[c].u - ref[i].u, cur[c].v - ref[i].v), 20.0);
      flow_u.push_back(cur[c].u - ref[i].u);
      flow_v.push_back(cur[c].v - ref[i].v);
    }
    EXPECT_GT(NearMedianFlow(flow_u, flow_v, 5.0), 0.85 * n_narrow)
        << "frame " << frame;
  }
}

class SearchByProjectionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::mt19937 rng(5);
    // A 20 x 15 lattice of keypoints 30 px apart, octave by position.
    for (int y = 0; y < 15; ++y) {
      for (int x = 0; x < 20; ++x) {
        keypoints_.push_back(MakeKeypoint(20.f + 30.f * x, 20.f + 30.f * y,
                                          (x + y) % 3, 45.f));
        Append(RandomDescriptor(&rng), &descriptors_);
      }
    }
    grid_ = KeypointGrid(keypoints_);
  }

  // A point whose descriptor is keypoint k's with `bits` flipped, predicted
  // at keypoint k's position plus (du, dv) and at its octave.
  ProjectedPoint PointNear(int k, double du, double dv, int bits) {
    std::mt19937 rng(100 + k + bits);
    ProjectedPoint p;
    p.u = keypoints_[k].u + du;
    p.v = keypoints_[k].v + dv;
    p.octave = keypoints_[k].octave;
    p.descriptor = FlipBits(Get(descriptors_, k), bits, &rng);
    return p;
  }

  std::vector<Keypoint> keypoints_;
  std::vector<uint8_t> descriptors_;
  KeypointGrid grid_;
};

TEST_F(SearchByProjectionTest, FindsThePlantedKeypoint) {
  // Keypoint 47 is at octave (7 + 2) % 3 = 0: radius 4 px.
  ASSERT_EQ(keypoints_[47].octave, 0);
  std::vector<ProjectedPoint> points = {PointNear(47, 2.0, -1.5, 20),
                                        PointNear(48, 0.5, 0.5, 60)};
  std::vector<int> point_to_keypoint;
  ProjectionMatchOptions options;
  EXPECT_EQ(SearchByProjection(points, keypoints_, descriptors_, grid_, options,
                               &point_to_keypoint),
            2);
  EXPECT_EQ(point_to_keypoint, (std::vector<int>{47, 48}));
  // TH_HIGH = 100 allowed 60 flipped bits; TH_LOW does not.
  options.max_distance = kThLow;
  SearchByProjection(points, keypoints_, descriptors_, grid_, options,
                     &point_to_keypoint);
  EXPECT_EQ(point_to_keypoint, (std::vector<int>{47, -1}));
}

TEST_F(SearchByProjectionTest, RespectsTheRadius) {
  ProjectionMatchOptions options;  // radius_factor 4, scale 1.2.
  std::vector<int> point_to_keypoint;
  // Octave 0: 4 px.
  ASSERT_EQ(keypoints_[47].octave, 0);
  std::vector<ProjectedPoint> points = {PointNear(47, 3.9, 0, 5)};
  SearchByProjection(points, keypoints_, descriptors_, grid_, options,
                     &point_to_keypoint);
  EXPECT_EQ(point_to_keypoint[0], 47);
  points = {PointNear(47, 3.0, 3.0, 5)};  // 4.24 px.
  SearchByProjection(points, keypoints_, descriptors_, grid_, options,
                     &point_to_keypoint);
  EXPECT_EQ(point_to_keypoint[0], -1);
  // Octave 2: 4 * 1.44 = 5.76 px.
  ASSERT_EQ(keypoints_[46].octave, 2);
  points = {PointNear(46, 0, 5.7, 5)};
  SearchByProjection(points, keypoints_, descriptors_, grid_, options,
                     &point_to_keypoint);
  EXPECT_EQ(point_to_keypoint[0], 46);
  points = {PointNear(46, 0, 5.8, 5)};
  SearchByProjection(points, keypoints_, descriptors_, grid_, options,
                     &point_to_keypoint);
  EXPECT_EQ(point_to_keypoint[0], -1);
  // The per-point radius scale and the radius factor widen the window.
  points[0].radius_scale = 1.1;
  SearchByProjection(points, keypoints_, descriptors_, grid_, options,
                     &point_to_keypoint);
  EXPECT_EQ(point_to_keypoint[0], 46);
  points[0].radius_scale = 1.0;
  options.radius_factor = 15.0;
  points = {PointNear(47, 12.0, 0, 5)};
  SearchByProjection(points, keypoints_, descriptors_, grid_, options,
                     &point_to_keypoint);
  EXPECT_EQ(point_to_keypoint[0], 47);
}

TEST_F(SearchByProjectionTest, OctaveWindowAvailabilityAndOrientation) {
  ProjectionMatchOptions options;
  std::vector<int> point_to_keypoint;
  // Predicted one octave too fine: [pred - 1, pred] misses it.
  ProjectedPoint p = PointNear(46, 0, 0, 5);  // Keypoint octave 2.
  p.octave = 1;
  std::vector<ProjectedPoint> points = {p};
  SearchByProjection(points, keypoints_, descriptors_, grid_, options,
                     &point_to_keypoint);
  EXPECT_EQ(point_to_keypoint[0], -1);
  options.octaves_above = 1;
  SearchByProjection(points, keypoints_, descriptors_, grid_, options,
                     &point_to_keypoint);
  EXPECT_EQ(point_to_keypoint[0], 46);
  // Predicted one octave too coarse: found, the window reaches one below.
  points[0].octave = 3;
  options.octaves_above = 0;
  SearchByProjection(points, keypoints_, descriptors_, grid_, options,
                     &point_to_keypoint);
  EXPECT_EQ(point_to_keypoint[0], 46);

  // A taken keypoint is not offered.
  points = {PointNear(47, 0, 0, 5)};
  std::vector<bool> available(keypoints_.size(), true);
  available[47] = false;
  SearchByProjection(points, keypoints_, descriptors_, grid_, options,
                     &point_to_keypoint, &available);
  EXPECT_EQ(point_to_keypoint[0], -1);

  // Rotation check: 12 points agree (keypoint angle 45, point angle 55),
  // one disagrees (point angle 200).
  points.clear();
  for (int k = 100; k < 113; ++k) {
    points.push_back(PointNear(k, 0.5, 0.5, 5));
    points.back().angle_deg = k < 112 ? 55.f : 200.f;
  }
  options.check_orientation = true;
  EXPECT_EQ(SearchByProjection(points, keypoints_, descriptors_, grid_,
                               options, &point_to_keypoint),
            12);
  EXPECT_EQ(point_to_keypoint.back(), -1);
  options.check_orientation = false;
  EXPECT_EQ(SearchByProjection(points, keypoints_, descriptors_, grid_,
                               options, &point_to_keypoint),
            13);
}

TEST_F(SearchByProjectionTest, AKeypointGoesToTheBestPoint) {
  ProjectionMatchOptions options;
  std::vector<int> point_to_keypoint;
  // Both want keypoint 47; the second is closer in descriptor space.
  std::vector<ProjectedPoint> points = {PointNear(47, 1, 0, 30),
                                        PointNear(47, -1, 0, 8),
                                        PointNear(47, 0, 1, 30)};
  EXPECT_EQ(SearchByProjection(points, keypoints_, descriptors_, grid_, options,
                               &point_to_keypoint),
            1);
  EXPECT_EQ(point_to_keypoint, (std::vector<int>{-1, 47, -1}));
  // Equal distances: the lower point index keeps it.
  points = {PointNear(47, 1, 0, 8), PointNear(47, 1, 0, 8)};
  SearchByProjection(points, keypoints_, descriptors_, grid_, options,
                     &point_to_keypoint);
  EXPECT_EQ(point_to_keypoint, (std::vector<int>{47, -1}));
}

TEST_F(SearchByProjectionTest, AmbiguousCandidatesAtOneOctaveFailTheRatio) {
  // Two keypoints 3 px apart, same octave, near-identical descriptors.
  std::mt19937 rng(9);
  std::vector<Keypoint> keypoints = {MakeKeypoint(100, 100, 0),
                                     MakeKeypoint(103, 100, 0),
                                     MakeKeypoint(200, 100, 0),
                                     MakeKeypoint(203, 100, 1)};
  const Descriptor d = RandomDescriptor(&rng);
  const Descriptor e = RandomDescriptor(&rng);
  std::vector<uint8_t> descriptors;
  Append(FlipBits(d, 10, &rng), &descriptors);
  Append(FlipBits(d, 11, &rng), &descriptors);
  Append(FlipBits(e, 10, &rng), &descriptors);
  Append(FlipBits(e, 11, &rng), &descriptors);
  const KeypointGrid grid(keypoints);
  ProjectedPoint p1, p2;
  p1.u = 101.5, p1.v = 100, p1.descriptor = d;
  // Different octaves: the ratio test does not apply (ORB-SLAM).
  p2.u = 201.5, p2.v = 100, p2.octave = 1, p2.descriptor = e;
  std::vector<int> point_to_keypoint;
  SearchByProjection({p1, p2}, keypoints, descriptors, grid,
                     ProjectionMatchOptions(), &point_to_keypoint);
  EXPECT_EQ(point_to_keypoint, (std::vector<int>{-1, 2}));
}

TEST(MatchDescriptorsTest, RatioMutualAndThreshold) {
  std::mt19937 rng(11);
  std::vector<uint8_t> a, b;
  std::vector<Descriptor> base;
  for (int i = 0; i < 30; ++i) base.push_back(RandomDescriptor(&rng));
  // a[i] ~ b[29 - i] for i < 20; a[20..29] have no counterpart.
  for (int i = 0; i < 30; ++i) {
    Append(i < 20 ? FlipBits(base[i], 8, &rng) : RandomDescriptor(&rng), &a);
  }
  for (int i = 0; i < 30; ++i) {
    const int j = 29 - i;
    Append(j < 20 ? base[j] : RandomDescriptor(&rng), &b);
  }
  const std::vector<DescriptorMatch> matches =
      MatchDescriptors(a, b, DescriptorMatchOptions());
  ASSERT_EQ(matches.size(), 20u);
  for (int i = 0; i < 20; ++i) {
    EXPECT_EQ(matches[i].index_a, i);
    EXPECT_EQ(matches[i].index_b, 29 - i);
    EXPECT_EQ(matches[i].distance, 8);
  }
  DescriptorMatchOptions strict;
  strict.max_distance = 7;
  EXPECT_TRUE(MatchDescriptors(a, b, strict).empty());

  // Two a's close to one b: mutual keeps only the closer, non-mutual both.
  std::vector<uint8_t> a2, b2;
  Append(FlipBits(base[0], 4, &rng), &a2);
  Append(FlipBits(base[0], 2, &rng), &a2);
  Append(base[0], &b2);
  Append(base[1], &b2);
  std::vector<DescriptorMatch> m = MatchDescriptors(a2, b2, DescriptorMatchOptions());
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].index_a, 1);
  DescriptorMatchOptions loose;
  loose.mutual = false;
  EXPECT_EQ(MatchDescriptors(a2, b2, loose).size(), 2u);

  // Ambiguous b's fail the ratio test unless it is off.
  std::vector<uint8_t> b3;
  Append(FlipBits(base[0], 5, &rng), &b3);
  Append(FlipBits(base[0], 6, &rng), &b3);
  std::vector<uint8_t> a3;
  Append(base[0], &a3);
  EXPECT_TRUE(MatchDescriptors(a3, b3, DescriptorMatchOptions()).empty());
  loose.nn_ratio = 1.0;
  EXPECT_EQ(MatchDescriptors(a3, b3, loose).size(), 1u);
  EXPECT_TRUE(MatchDescriptors({}, b3, loose).empty());
}

TEST(MatchDescriptorsTest, ShiftedSyntheticImageGivesTheShift) {
  const cv::Mat big = test::SyntheticTexture(720, 520, 31);
  const int dx = 12, dy = -9;
  const cv::Mat a_image = big(cv::Rect(20 + dx, 20 + dy, 640, 480)).clone();
  const cv::Mat b_image = big(cv::Rect(20, 20, 640, 480)).clone();
  // A point at (x, y) in a is at (x + dx, y + dy) in b.
  const Camera camera = test::PinholeCamera(640, 480);
  const OrbExtractor extractor{OrbOptions()};
  std::vector<Keypoint> ka, kb;
  std::vector<uint8_t> da, db;
  extractor.Extract(a_image, camera, &ka, &da);
  extractor.Extract(b_image, camera, &kb, &db);
  const std::vector<DescriptorMatch> matches =
      MatchDescriptors(da, db, DescriptorMatchOptions());
  ASSERT_GT(matches.size(), 300u);
  std::set<int> used_b;
  int right = 0;
  for (const DescriptorMatch& m : matches) {
    EXPECT_TRUE(used_b.insert(m.index_b).second) << "mutual is one-to-one";
    const Keypoint& p = ka[m.index_a];
    const Keypoint& q = kb[m.index_b];
    // Exact at octave 0. Elsewhere both detections are rounded to their
    // level's pixels: the displacement is off by less than a level pixel.
    const double tolerance =
        p.octave == 0 && q.octave == 0
            ? 1e-3
            : std::max(extractor.ScaleFactors()[p.octave],
                       extractor.ScaleFactors()[q.octave]);
    if (std::abs(q.u - p.u - dx) <= tolerance &&
        std::abs(q.v - p.v - dy) <= tolerance) {
      ++right;
    }
  }
  EXPECT_GE(right, 0.97 * matches.size()) << right << " of " << matches.size();
}

TEST(MedianDescriptorTest, PicksTheCentralDescriptor) {
  std::mt19937 rng(13);
  const Descriptor base = RandomDescriptor(&rng);
  Descriptor d1 = base, d3 = base, d4 = base;
  d1[0] ^= 0x01;                    // bit a
  d3[1] ^= 0x01;                    // bit b
  d4[1] ^= 0x01, d4[2] ^= 0x01;     // bits b, c
  std::vector<uint8_t> blob;
  Append(RandomDescriptor(&rng), &blob);  // Far from all.
  Append(d1, &blob);
  Append(base, &blob);
  Append(d3, &blob);
  Append(d4, &blob);
  EXPECT_EQ(MedianDescriptorIndex(blob), 2);
  EXPECT_EQ(MedianDescriptorIndex({}), -1);
  std::vector<uint8_t> bad(kDescriptorBytes + 1);
  EXPECT_THROW(MedianDescriptorIndex(bad), CheckError);
}

}  // namespace
}  // namespace slamdb
