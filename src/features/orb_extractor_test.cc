#include "features/orb_extractor.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <utility>

#include <gtest/gtest.h>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "features/features_test_util.h"
#include "features/matcher.h"
#include "features/orb_extractor_reference.h"
#include "util/check.h"
#include "test_paths.h"

namespace slamdb {
namespace {

// Signed difference a - b of two angles in degrees, in (-180, 180].
double AngleDiff(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d > 180) d -= 360;
  if (d <= -180) d += 360;
  return d;
}

// Keypoints of octave 0 indexed by their integer raw position.
std::map<std::pair<int, int>, int> Level0ByPosition(
    const std::vector<Keypoint>& keypoints) {
  std::map<std::pair<int, int>, int> by_position;
  for (int i = 0; i < static_cast<int>(keypoints.size()); ++i) {
    if (keypoints[i].octave != 0) continue;
    by_position[{static_cast<int>(std::lround(keypoints[i].raw_u)),
                 static_cast<int>(std::lround(keypoints[i].raw_v))}] = i;
  }
  return by_position;
}

// Checks the properties every extraction must have.
void ExpectWellFormed(const OrbExtractor& extractor, const cv::Mat& image,
                      const Camera& camera,
                      const std::vector<Keypoint>& keypoints,
                      const std::vector<uint8_t>& descriptors) {
  const OrbOptions& options = extractor.Options();
  ASSERT_EQ(descriptors.size(), keypoints.size() * kDescriptorBytes);
  EXPECT_LE(static_cast<int>(keypoints.size()), options.num_features);
  int previous_octave = 0;
  for (const Keypoint& kp : keypoints) {
    ASSERT_GE(kp.octave, 0);
    ASSERT_LT(kp.octave, options.num_levels);
    EXPECT_GE(kp.octave, previous_octave) << "keypoints come level by level";
    previous_octave = kp.octave;
    EXPECT_GE(kp.angle_deg, 0.f);
    EXPECT_LT(kp.angle_deg, 360.f);
    // The edge threshold holds at the keypoint's own level.
    const double scale = extractor.ScaleFactors()[kp.octave];
    const double level_cols = std::lround(image.cols / scale);
    const double level_rows = std::lround(image.rows / scale);
    const double x = kp.raw_u / scale, y = kp.raw_v / scale;
    EXPECT_GE(x, options.edge_threshold - 1e-3);
    EXPECT_GE(y, options.edge_threshold - 1e-3);
    EXPECT_LT(x, level_cols - options.edge_threshold + 1e-3);
    EXPECT_LT(y, level_rows - options.edge_threshold + 1e-3);
    const Eigen::Vector2d u =
        camera.ImageToUndistorted(Eigen::Vector2d(kp.raw_u, kp.raw_v));
    EXPECT_NEAR(kp.u, u.x(), 1e-3);
    EXPECT_NEAR(kp.v, u.y(), 1e-3);
  }
}

// Every cell of a cells x cells grid over the image holds more than
// min_fraction of the keypoints a uniform spread would put there (and at
// least one).
void ExpectEvenSpread(const std::vector<Keypoint>& keypoints, int width,
                      int height, int cells, double min_fraction) {
  std::vector<int> count(cells * cells, 0);
  for (const Keypoint& kp : keypoints) {
    const int cx = std::min(cells - 1, static_cast<int>(kp.raw_u * cells / width));
    const int cy =
        std::min(cells - 1, static_cast<int>(kp.raw_v * cells / height));
    ++count[cy * cells + cx];
  }
  const double expected =
      static_cast<double>(keypoints.size()) / (cells * cells);
  for (int c = 0; c < cells * cells; ++c) {
    EXPECT_GT(count[c], std::max(0.0, min_fraction * expected - 1))
        << "cell (" << c % cells << ", " << c / cells << ") has " << count[c]
        << " keypoints, a uniform spread gives " << expected;
  }
}

// The cells of ORB-SLAM's layout over `region`, as the extractor's original
// per-cell detector laid them out (kept here verbatim as the reference):
// round(width / cell_size) columns of ceil(width / columns) pixels, the last
// clipped, rows alike; empty cells dropped.
std::vector<cv::Rect> ReferenceCells(const cv::Rect& region, int cell_size) {
  const int num_cols = std::max(
      1, static_cast<int>(std::lround(static_cast<double>(region.width) /
                                      cell_size)));
  const int num_rows = std::max(
      1, static_cast<int>(std::lround(static_cast<double>(region.height) /
                                      cell_size)));
  const int cell_w = (region.width + num_cols - 1) / num_cols;
  const int cell_h = (region.height + num_rows - 1) / num_rows;
  std::vector<cv::Rect> cells;
  for (int row = 0; row < num_rows; ++row) {
    const int y0 = region.y + row * cell_h;
    const int y1 = std::min(y0 + cell_h, region.y + region.height);
    for (int col = 0; col < num_cols; ++col) {
      const int x0 = region.x + col * cell_w;
      const int x1 = std::min(x0 + cell_w, region.x + region.width);
      if (x1 > x0 && y1 > y0) cells.emplace_back(x0, y0, x1 - x0, y1 - y0);
    }
  }
  return cells;
}

// (x, y, response) of a corner, comparable in sets.
using CornerKey = std::tuple<int, int, float>;

// cv::FAST with non-maximum suppression on `cell` alone (grown by the FAST
// radius so that corners can fall on all of its pixels): what ORB-SLAM's
// per-cell detection finds there.
std::set<CornerKey> PerCellFast(const cv::Mat& level, const cv::Rect& cell,
                                int threshold) {
  const cv::Rect roi(cell.x - 3, cell.y - 3, cell.width + 6, cell.height + 6);
  std::vector<cv::KeyPoint> found;
  cv::FAST(level(roi), found, threshold, true);
  std::set<CornerKey> corners;
  for (const cv::KeyPoint& k : found) {
    corners.emplace(static_cast<int>(std::lround(k.pt.x)) + roi.x,
                    static_cast<int>(std::lround(k.pt.y)) + roi.y, k.response);
  }
  return corners;
}

// Pixels of `cell` whose 8 neighbours all lie in it.
bool InCellInterior(const cv::Rect& cell, int x, int y) {
  return x > cell.x && y > cell.y && x < cell.x + cell.width - 1 &&
         y < cell.y + cell.height - 1;
}

TEST(OrbOptionsTest, DefaultsAreValidAndBadValuesAreNot) {
  EXPECT_TRUE(OrbOptions().Check());
  OrbOptions options;
  options.scale_factor = 1.0;
  EXPECT_FALSE(options.Check());
  options = OrbOptions();
  options.edge_threshold = kMinEdgeThreshold - 1;
  EXPECT_FALSE(options.Check());
  options = OrbOptions();
  options.min_fast_threshold = options.fast_threshold + 1;
  EXPECT_FALSE(options.Check());
  options = OrbOptions();
  options.fast_threshold = kMaxFastThreshold + 1;
  EXPECT_FALSE(options.Check());
  options = OrbOptions();
  options.num_features = 0;
  EXPECT_FALSE(options.Check());
  EXPECT_THROW(OrbExtractor{options}, CheckError);
}

TEST(OrbExtractorTest, ScalesSigmasAndQuotas) {
  OrbOptions options;
  options.num_features = 1000;
  const OrbExtractor extractor(options);
  ASSERT_EQ(extractor.ScaleFactors().size(), 8u);
  for (int l = 0; l < 8; ++l) {
    const double s = std::pow(1.2, l);
    EXPECT_NEAR(extractor.ScaleFactors()[l], s, 1e-12);
    EXPECT_NEAR(extractor.InvScaleFactors()[l], 1 / s, 1e-12);
    EXPECT_NEAR(extractor.LevelSigma2()[l], s * s, 1e-12);
    EXPECT_NEAR(extractor.InvLevelSigma2()[l], 1 / (s * s), 1e-12);
  }
  const std::vector<int>& quota = extractor.FeaturesPerLevel();
  ASSERT_EQ(quota.size(), 8u);
  int sum = 0;
  for (int q : quota) sum += q;
  EXPECT_EQ(sum, 1000);
  // ORB-SLAM's split: 1000 (1 - 1/1.2) / (1 - 1.2^-8) = 217.2 at level 0.
  EXPECT_EQ(quota[0], 217);
  for (int l = 1; l < 8; ++l) {
    EXPECT_NEAR(quota[l], quota[l - 1] / 1.2, 1.0) << "level " << l;
  }
  EXPECT_EQ(PyramidScaleFactors(3, 2.0), (std::vector<double>{1, 2, 4}));
}

TEST(OrbExtractorTest, CircularPatchIsSymmetric) {
  const std::vector<int> umax = CircularPatchHalfWidths(15);
  ASSERT_EQ(umax.size(), 16u);
  EXPECT_EQ(umax[0], 15);
  for (int v = 1; v <= 15; ++v) EXPECT_LE(umax[v], umax[v - 1]);
  // (u, v) in the patch <=> (v, u) in the patch.
  for (int v = -15; v <= 15; ++v) {
    for (int u = -15; u <= 15; ++u) {
      const bool in = std::abs(u) <= umax[std::abs(v)];
      const bool transposed_in = std::abs(v) <= umax[std::abs(u)];
      EXPECT_EQ(in, transposed_in) << u << ", " << v;
    }
  }
}

TEST(OrbExtractorTest, IntensityCentroidPointsToTheBrightSide) {
  const std::vector<int> umax = CircularPatchHalfWidths(15);
  cv::Mat image(41, 41, CV_8UC1, cv::Scalar(0));
  image.colRange(21, 41).setTo(200);  // Bright to the right (+x).
  EXPECT_NEAR(AngleDiff(IntensityCentroidAngle(image, 20, 20, umax), 0), 0,
              1e-3);
  image.setTo(0);
  image.rowRange(21, 41).setTo(200);  // Bright below (+y).
  EXPECT_NEAR(IntensityCentroidAngle(image, 20, 20, umax), 90, 1e-3);
  image.setTo(0);
  image.colRange(0, 20).setTo(200);  // Bright to the left.
  EXPECT_NEAR(IntensityCentroidAngle(image, 20, 20, umax), 180, 1e-3);
}

// The vectorized moments are exact: the angle equals the one from summing
// the patch pixel by pixel, for the default radius and for another one.
TEST(OrbExtractorTest, IntensityCentroidEqualsNaiveSums) {
  const cv::Mat image = test::SyntheticTexture(120, 90, 13);
  for (int radius : {kOrientationPatchRadius, 9}) {
    const std::vector<int> umax = CircularPatchHalfWidths(radius);
    for (int y = radius; y < image.rows - radius; y += 3) {
      for (int x = radius; x < image.cols - radius; x += 2) {
        // The naive sums of the reference (pixel by pixel over the patch).
        const float expected = test::reference::Angle(image, x, y, umax);
        ASSERT_EQ(IntensityCentroidAngle(image, x, y, umax), expected)
            << "radius " << radius << " at " << x << ", " << y;
        ASSERT_EQ(
            IntensityCentroidAngle(image, x, y, umax, SimdCode::kBaseline),
            expected)
            << "radius " << radius << " at " << x << ", " << y;
      }
    }
  }
}

TEST(OrbExtractorTest, OrientationFollowsAnImageRotation) {
  const std::vector<int> umax = CircularPatchHalfWidths(15);
  // Smooth texture plus an off-centre blob, so that the centroid is well
  // away from the centre and bilinear resampling barely moves it.
  cv::Mat image = test::SyntheticTexture(201, 201, 7);
  cv::GaussianBlur(image, image, cv::Size(0, 0), 2.0);
  cv::circle(image, cv::Point(108, 96), 5, cv::Scalar(255), cv::FILLED);
  cv::GaussianBlur(image, image, cv::Size(0, 0), 1.0);
  const float angle0 = IntensityCentroidAngle(image, 100, 100, umax);
  for (double rotation : {10.0, 33.0, 45.0, 90.0, 137.0, 250.0}) {
    // cv::getRotationMatrix2D turns the content counter-clockwise on screen,
    // i.e. by -rotation in image coordinates (y down).
    const cv::Mat m =
        cv::getRotationMatrix2D(cv::Point2f(100, 100), rotation, 1.0);
    cv::Mat rotated;
    cv::warpAffine(image, rotated, m, image.size(), cv::INTER_LINEAR);
    const float angle = IntensityCentroidAngle(rotated, 100, 100, umax);
    EXPECT_NEAR(AngleDiff(angle - angle0 + rotation, 0), 0, 2.0)
        << "rotation " << rotation << ": " << angle0 << " -> " << angle;
  }
}

// Descriptors of level-0 keypoints equal OpenCV's ORB descriptors of the
// same keypoints (same pattern, same smoothing, same rounding).
TEST(OrbExtractorTest, DescriptorsEqualOpenCvOrbAtLevelZero) {
  const cv::Mat image = test::SyntheticTexture(400, 300, 3);
  const Camera camera = test::PinholeCamera(image.cols, image.rows);
  const OrbExtractor extractor{OrbOptions()};
  std::vector<Keypoint> keypoints;
  std::vector<uint8_t> descriptors;
  extractor.Extract(image, camera, &keypoints, &descriptors);

  std::vector<cv::KeyPoint> cv_keypoints;
  std::vector<int> ours;
  for (int i = 0; i < static_cast<int>(keypoints.size()); ++i) {
    const Keypoint& kp = keypoints[i];
    if (kp.octave != 0) continue;
    // Away from the border, where OpenCV's own padding does not matter.
    if (kp.raw_u < 40 || kp.raw_v < 40 || kp.raw_u > image.cols - 40 ||
        kp.raw_v > image.rows - 40) {
      continue;
    }
    cv_keypoints.emplace_back(cv::Point2f(kp.raw_u, kp.raw_v), 31.f,
                              kp.angle_deg, 0.f, 0);
    ours.push_back(i);
  }
  ASSERT_GT(cv_keypoints.size(), 50u);
  const size_t given = cv_keypoints.size();
  cv::Mat cv_descriptors;
  cv::ORB::create(500, 1.2f, 8, 31, 0, 2, cv::ORB::HARRIS_SCORE, 31)
      ->compute(image, cv_keypoints, cv_descriptors);
  ASSERT_EQ(cv_keypoints.size(), given);
  ASSERT_EQ(cv_descriptors.cols, kDescriptorBytes);
  int differing = 0;
  for (size_t k = 0; k < given; ++k) {
    EXPECT_FLOAT_EQ(cv_keypoints[k].angle, keypoints[ours[k]].angle_deg);
    const int d = HammingDistance(cv_descriptors.ptr<uint8_t>(k),
                                  DescriptorAt(descriptors, ours[k]));
    if (d != 0) ++differing;
  }
  EXPECT_EQ(differing, 0) << "of " << given;
}

// Every level's descriptors are those of the level smoothed as cv::ORB
// smooths it (a view into a reflect-padded copy, blurred in place), for
// every keypoint: the extractor's cheaper smoothing and its reuse of buffers
// from level to level change no bit.
TEST(OrbExtractorTest, DescriptorsUseOrbSmoothingOnEveryLevel) {
  const cv::Mat image = test::SyntheticTexture(640, 480, 17);
  const OrbExtractor extractor{OrbOptions()};
  std::vector<Keypoint> keypoints;
  std::vector<uint8_t> descriptors;
  extractor.Extract(image, test::PinholeCamera(image.cols, image.rows),
                    &keypoints, &descriptors);
  std::vector<cv::Mat> smoothed;
  cv::Mat level = image;
  for (int l = 0; l < extractor.Options().num_levels; ++l) {
    if (l > 0) {
      cv::Mat smaller;
      cv::resize(level, smaller,
                 cv::Size(static_cast<int>(std::lround(
                              image.cols * extractor.InvScaleFactors()[l])),
                          static_cast<int>(std::lround(
                              image.rows * extractor.InvScaleFactors()[l]))),
                 0, 0, cv::INTER_LINEAR);
      level = smaller;
    }
    cv::Mat padded;
    cv::copyMakeBorder(level, padded, 3, 3, 3, 3, cv::BORDER_REFLECT_101);
    cv::Mat view = padded(cv::Rect(3, 3, level.cols, level.rows));
    cv::GaussianBlur(view, view, cv::Size(7, 7), 2, 2, cv::BORDER_REFLECT_101);
    smoothed.push_back(view);
  }
  std::set<int> octaves;
  for (int i = 0; i < static_cast<int>(keypoints.size()); ++i) {
    const Keypoint& kp = keypoints[i];
    const cv::Mat& s = smoothed[kp.octave];
    // Invert the pixel-centre mapping to the level's integer position.
    const int x = static_cast<int>(
        std::lround((kp.raw_u + 0.5) * s.cols / image.cols - 0.5));
    const int y = static_cast<int>(
        std::lround((kp.raw_v + 0.5) * s.rows / image.rows - 0.5));
    uint8_t expected[kDescriptorBytes];
    ComputeOrbDescriptor(s, x, y, kp.angle_deg, expected);
    ASSERT_EQ(HammingDistance(expected, DescriptorAt(descriptors, i)), 0)
        << "keypoint " << i << " octave " << kp.octave;
    octaves.insert(kp.octave);
  }
  EXPECT_EQ(octaves.size(), 8u);
}

// The one-pass detection against ORB-SLAM's per-cell FAST, cell by cell
// (cells as the original detector laid them out): a cell that has a corner
// from the pass at fast_threshold has per-cell FAST's corners at that
// threshold, the same on the cell's interior and a subset on its border
// rows and columns (where non-maximum suppression now also sees the next
// cell); any other cell has exactly per-cell FAST's corners at
// min_fast_threshold. So every cell in which per-cell FAST finds a corner at
// the low threshold gets one.
// cv::FAST with non-maximum suppression on `rect` grown by its radius, as
// (x, y, response) in its order: what DetectFastOnRect must reproduce.
std::vector<CornerKey> CvFastOnRect(const cv::Mat& level, const cv::Rect& rect,
                                    int threshold) {
  const cv::Rect roi(rect.x - 3, rect.y - 3, rect.width + 6, rect.height + 6);
  std::vector<cv::KeyPoint> found;
  cv::FAST(level(roi), found, threshold, true);
  std::vector<CornerKey> corners;
  for (const cv::KeyPoint& k : found) {
    corners.emplace_back(static_cast<int>(std::lround(k.pt.x)) + roi.x,
                         static_cast<int>(std::lround(k.pt.y)) + roi.y,
                         k.response);
  }
  return corners;
}

TEST(OrbExtractorTest, DetectFastOnRectEqualsCvFast) {
  std::vector<cv::Mat> images;
  images.push_back(test::SyntheticTexture(300, 200, 5));
  // Noise: corners everywhere, all scores, many ties between neighbours.
  cv::Mat noise(120, 160, CV_8UC1);
  cv::RNG rng(7);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  images.push_back(noise);
  cv::Mat binary = noise > 128;  // Only the extreme differences 0 and 255.
  images.push_back(binary);
  cv::Mat low_contrast;
  test::SyntheticTexture(300, 200, 9).convertTo(low_contrast, CV_8U, 0.1, 120);
  images.push_back(low_contrast);
  const std::string dir = test::VamrDeskDir();
  if (!dir.empty()) {
    for (int frame : {1, 450}) {
      images.push_back(test::ReadVamrDeskFrame(dir, frame));
    }
  }
  size_t total = 0;
  for (const cv::Mat& image : images) {
    ASSERT_FALSE(image.empty());
    // A view whose step is not its width, too.
    const cv::Mat view = image(cv::Rect(1, 2, image.cols - 3, image.rows - 2));
    for (const cv::Mat& level : {image, view}) {
      std::vector<cv::Rect> rects = {
          cv::Rect(3, 3, level.cols - 6, level.rows - 6),
          cv::Rect(19, 19, level.cols - 38, level.rows - 38)};
      // Small rects of every width around the 16- and 32-pixel blocks.
      for (int width = 1; width <= 80; ++width) {
        const int x = 3 + rng.uniform(0, level.cols - 6 - width + 1);
        const int height = rng.uniform(1, 40);
        const int y = 3 + rng.uniform(0, level.rows - 6 - height + 1);
        rects.emplace_back(x, y, width, height);
      }
      for (const cv::Rect& rect : rects) {
        for (int threshold : {0, 1, 7, 20, 60, 254, 255}) {
          const std::vector<CornerKey> expected =
              CvFastOnRect(level, rect, threshold);
          for (SimdCode code : {SimdCode::kBest, SimdCode::kBaseline}) {
            std::vector<FastCorner> corners;
            DetectFastOnRect(level, rect, threshold, &corners, code);
            std::vector<CornerKey> got;
            for (const FastCorner& c : corners) {
              got.emplace_back(c.x, c.y, c.response);
            }
            ASSERT_EQ(got, expected)
                << "rect " << rect << " threshold " << threshold << " code "
                << static_cast<int>(code);
          }
          total += expected.size();
        }
      }
    }
  }
  EXPECT_GT(total, 10000u);
  std::vector<FastCorner> corners;
  const cv::Mat image = images[0];
  EXPECT_THROW(DetectFastOnRect(image, cv::Rect(2, 3, 10, 10), 20, &corners),
               CheckError);
  // cv::FAST is inconsistent above 255 (its vector code truncates the
  // threshold to 8 bits, its scalar code does not).
  EXPECT_THROW(DetectFastOnRect(image, cv::Rect(3, 3, 10, 10), 256, &corners),
               CheckError);
  EXPECT_THROW(DetectFastOnRect(image, cv::Rect(3, 3, 10, 10), -1, &corners),
               CheckError);
  EXPECT_THROW(
      DetectFastOnRect(image, cv::Rect(3, 3, image.cols - 5, 10), 20, &corners),
      CheckError);
}

TEST(OrbExtractorTest, DetectFastCornersMatchesPerCellFast) {
  std::vector<cv::Mat> images;
  // Texture with a low-contrast half, where many cells need the retry.
  cv::Mat synthetic = test::SyntheticTexture(752, 480, 21);
  cv::Mat right = synthetic.colRange(376, 752);
  right.convertTo(right, CV_8U, 0.15, 110);
  images.push_back(synthetic);
  const std::string dir = test::VamrDeskDir();
  if (!dir.empty()) {
    for (int frame : {1, 300}) images.push_back(test::ReadVamrDeskFrame(dir, frame));
  }
  const OrbOptions options;
  int first_pass_cells = 0, retried_cells = 0, filled_by_retry = 0;
  int border_differences = 0;
  for (const cv::Mat& image : images) {
    ASSERT_FALSE(image.empty());
    for (double scale : {1.0, 1.2 * 1.2 * 1.2, 3.5}) {
      cv::Mat level;
      cv::resize(image, level,
                 cv::Size(static_cast<int>(std::lround(image.cols / scale)),
                          static_cast<int>(std::lround(image.rows / scale))),
                 0, 0, cv::INTER_LINEAR);
      const int edge = options.edge_threshold;
      const cv::Rect region(edge, edge, level.cols - 2 * edge,
                            level.rows - 2 * edge);
      std::vector<FastCorner> corners;
      DetectFastCorners(level, region, options, &corners);
      std::set<CornerKey> all;
      for (const FastCorner& c : corners) {
        ASSERT_TRUE(region.contains(cv::Point(c.x, c.y))) << c.x << ", " << c.y;
        all.emplace(c.x, c.y, c.response);
      }
      ASSERT_EQ(all.size(), corners.size()) << "a corner reported twice";

      size_t in_cells = 0;
      for (const cv::Rect& cell : ReferenceCells(region, options.cell_size)) {
        std::set<CornerKey> out;
        for (const CornerKey& c : all) {
          if (cell.contains(cv::Point(std::get<0>(c), std::get<1>(c)))) {
            out.insert(c);
          }
        }
        in_cells += out.size();
        const std::set<CornerKey> high =
            PerCellFast(level, cell, options.fast_threshold);
        const std::set<CornerKey> low =
            PerCellFast(level, cell, options.min_fast_threshold);
        bool high_has_interior = false;
        bool first_pass = !out.empty();
        for (const CornerKey& c : high) {
          const bool interior =
              InCellInterior(cell, std::get<0>(c), std::get<1>(c));
          high_has_interior |= interior;
          if (!out.count(c)) {
            if (interior) first_pass = false;
            ++border_differences;
          }
        }
        for (const CornerKey& c : out) first_pass &= high.count(c) > 0;
        if (high_has_interior) {
          EXPECT_TRUE(first_pass) << "cell " << cell << " at scale " << scale;
        }
        if (first_pass) {
          ++first_pass_cells;
        } else {
          EXPECT_EQ(out, low) << "retried cell " << cell << " at scale "
                              << scale;
          EXPECT_FALSE(high_has_interior);
          ++retried_cells;
          if (!out.empty()) ++filled_by_retry;
        }
        if (!low.empty()) {
          EXPECT_FALSE(out.empty()) << "cell " << cell << " at scale " << scale;
        }
      }
      EXPECT_EQ(in_cells, all.size()) << "corners outside every cell";
    }
  }
  // The cases above all occurred.
  EXPECT_GT(first_pass_cells, 100);
  EXPECT_GT(retried_cells, 20);
  EXPECT_GT(filled_by_retry, 10);
  EXPECT_GT(border_differences, 0);
}

TEST(OrbExtractorTest, SyntheticImageCountSpreadAndLevels) {
  // The right half has a quarter of the contrast: keeping the strongest
  // corners would leave it nearly empty, the quadtree must not.
  cv::Mat image = test::SyntheticTexture(752, 480);
  cv::Mat right = image.colRange(376, 752);
  right.convertTo(right, CV_8U, 0.25, 96);
  const Camera camera = test::PinholeCamera(image.cols, image.rows);
  OrbOptions options;
  options.num_features = 1000;
  const OrbExtractor extractor(options);
  std::vector<Keypoint> keypoints;
  std::vector<uint8_t> descriptors;
  extractor.Extract(image, camera, &keypoints, &descriptors);
  ExpectWellFormed(extractor, image, camera, keypoints, descriptors);
  EXPECT_GE(keypoints.size(), 900u);
  ExpectEvenSpread(keypoints, image.cols, image.rows, 4, 0.5);
  std::vector<int> per_level(8, 0);
  for (const Keypoint& kp : keypoints) ++per_level[kp.octave];
  for (int l = 0; l < 8; ++l) {
    EXPECT_GE(per_level[l], extractor.FeaturesPerLevel()[l] * 0.8)
        << "level " << l;
  }
}

TEST(OrbExtractorTest, IsDeterministic) {
  const cv::Mat image = test::SyntheticTexture(640, 480, 11);
  const Camera camera = test::PinholeCamera(image.cols, image.rows);
  const OrbExtractor extractor{OrbOptions()};
  std::vector<Keypoint> k1, k2;
  std::vector<uint8_t> d1, d2;
  extractor.Extract(image, camera, &k1, &d1);
  extractor.Extract(image.clone(), camera, &k2, &d2);
  ASSERT_EQ(k1.size(), k2.size());
  ASSERT_FALSE(k1.empty());
  for (size_t i = 0; i < k1.size(); ++i) {
    EXPECT_EQ(k1[i].raw_u, k2[i].raw_u);
    EXPECT_EQ(k1[i].raw_v, k2[i].raw_v);
    EXPECT_EQ(k1[i].angle_deg, k2[i].angle_deg);
    EXPECT_EQ(k1[i].octave, k2[i].octave);
  }
  EXPECT_EQ(d1, d2);
}

// A 90-degree rotation maps pixels exactly: a level-0 corner found in both
// images has its orientation turned by exactly 90 degrees.
TEST(OrbExtractorTest, OrientationTurnsWithAnExactQuarterTurn) {
  const cv::Mat image = test::SyntheticTexture(480, 480, 5);
  cv::Mat rotated;
  cv::rotate(image, rotated, cv::ROTATE_90_CLOCKWISE);
  const Camera camera = test::PinholeCamera(image.cols, image.rows);
  const OrbExtractor extractor{OrbOptions()};
  std::vector<Keypoint> k1, k2;
  std::vector<uint8_t> d1, d2;
  extractor.Extract(image, camera, &k1, &d1);
  extractor.Extract(rotated, camera, &k2, &d2);
  const auto by_position = Level0ByPosition(k2);
  int common = 0;
  std::vector<int> distances;
  for (int i = 0; i < static_cast<int>(k1.size()); ++i) {
    if (k1[i].octave != 0) continue;
    // Clockwise: (x, y) -> (rows - 1 - y, x).
    const int x = static_cast<int>(std::lround(k1[i].raw_u));
    const int y = static_cast<int>(std::lround(k1[i].raw_v));
    const auto it = by_position.find({image.rows - 1 - y, x});
    if (it == by_position.end()) continue;
    ++common;
    EXPECT_NEAR(AngleDiff(k2[it->second].angle_deg, k1[i].angle_deg), 90.0,
                1e-3);
    distances.push_back(
        HammingDistance(DescriptorAt(d1, i), DescriptorAt(d2, it->second)));
  }
  ASSERT_GT(common, 50);
  // Rotated sampling rounds differently, yet the descriptor mostly holds.
  std::nth_element(distances.begin(), distances.begin() + distances.size() / 2,
                   distances.end());
  EXPECT_LT(distances[distances.size() / 2], 30);
}

// Shifting the image by whole pixels shifts level-0 keypoints by exactly that
// and leaves their descriptors unchanged; coarser levels see a sub-pixel
// shift and keep their descriptors close.
TEST(OrbExtractorTest, DescriptorsAreStableUnderTranslation) {
  const cv::Mat big = test::SyntheticTexture(700, 500, 9);
  const int dx = 5, dy = 3;
  const cv::Mat image = big(cv::Rect(dx, dy, 640, 480)).clone();
  const cv::Mat shifted = big(cv::Rect(0, 0, 640, 480)).clone();
  // A scene point at (x, y) in `image` is at (x + dx, y + dy) in `shifted`.
  const Camera camera = test::PinholeCamera(image.cols, image.rows);
  const OrbExtractor extractor{OrbOptions()};
  std::vector<Keypoint> k1, k2;
  std::vector<uint8_t> d1, d2;
  extractor.Extract(image, camera, &k1, &d1);
  extractor.Extract(shifted, camera, &k2, &d2);

  const auto by_position = Level0ByPosition(k2);
  int common = 0;
  for (int i = 0; i < static_cast<int>(k1.size()); ++i) {
    if (k1[i].octave != 0) continue;
    const int x = static_cast<int>(std::lround(k1[i].raw_u)) + dx;
    const int y = static_cast<int>(std::lround(k1[i].raw_v)) + dy;
    const auto it = by_position.find({x, y});
    if (it == by_position.end()) continue;
    ++common;
    EXPECT_EQ(k2[it->second].angle_deg, k1[i].angle_deg);
    EXPECT_EQ(HammingDistance(DescriptorAt(d1, i), DescriptorAt(d2, it->second)),
              0);
  }
  EXPECT_GT(common, 100);

  // All levels: nearest same-octave keypoint within a level pixel.
  std::vector<int> distances;
  for (int i = 0; i < static_cast<int>(k1.size()); ++i) {
    if (k1[i].octave == 0) continue;
    const double scale = extractor.ScaleFactors()[k1[i].octave];
    for (int j = 0; j < static_cast<int>(k2.size()); ++j) {
      if (k2[j].octave != k1[i].octave) continue;
      if (std::abs(k2[j].raw_u - k1[i].raw_u - dx) <= 0.75 * scale &&
          std::abs(k2[j].raw_v - k1[i].raw_v - dy) <= 0.75 * scale) {
        distances.push_back(
            HammingDistance(DescriptorAt(d1, i), DescriptorAt(d2, j)));
        break;
      }
    }
  }
  ASSERT_GT(distances.size(), 200u);
  std::nth_element(distances.begin(), distances.begin() + distances.size() / 2,
                   distances.end());
  EXPECT_LE(distances[distances.size() / 2], 25);
}

// A corner found at a coarse level and at level 0 maps to the same level-0
// position on average: positions follow the pixel-centre convention of
// cv::resize. (ORB-SLAM's x * scale is off by -(scale - 1) / 2 pixels; here
// that would average about -0.5 px over levels 3 to 7.) Squares far apart,
// so that the nearest level-0 corner is the same corner; their four corner
// polarities cancel the detector's own offsets.
TEST(OrbExtractorTest, CoarseLevelPositionsAreUnbiased) {
  cv::Mat image(480, 752, CV_8UC1, cv::Scalar(40));
  for (int y = 30; y + 30 < image.rows; y += 70) {
    for (int x = 30; x + 30 < image.cols; x += 70) {
      cv::rectangle(image, cv::Rect(x, y, 31, 31), cv::Scalar(210),
                    cv::FILLED);
    }
  }
  cv::GaussianBlur(image, image, cv::Size(0, 0), 1.0);
  const OrbExtractor extractor{OrbOptions()};
  std::vector<Keypoint> keypoints;
  std::vector<uint8_t> descriptors;
  extractor.Extract(image, test::PinholeCamera(752, 480), &keypoints,
                    &descriptors);
  double sum_u = 0, sum_v = 0;
  int n = 0;
  for (const Keypoint& p : keypoints) {
    if (p.octave < 3) continue;
    const double radius = 3 * extractor.ScaleFactors()[p.octave];
    double best = radius, du = 0, dv = 0;
    for (const Keypoint& q : keypoints) {
      if (q.octave != 0) continue;
      const double d = std::hypot(q.u - p.u, q.v - p.v);
      if (d < best) best = d, du = p.u - q.u, dv = p.v - q.v;
    }
    if (best < radius) sum_u += du, sum_v += dv, ++n;
  }
  ASSERT_GT(n, 400);
  EXPECT_LT(std::abs(sum_u / n), 0.25);
  EXPECT_LT(std::abs(sum_v / n), 0.25);
}

TEST(OrbExtractorTest, FlatImageGivesNoKeypoints) {
  const cv::Mat image(480, 640, CV_8UC1, cv::Scalar(90));
  const OrbExtractor extractor{OrbOptions()};
  std::vector<Keypoint> keypoints(3);
  std::vector<uint8_t> descriptors(7);
  extractor.Extract(image, test::PinholeCamera(640, 480), &keypoints,
                    &descriptors);
  EXPECT_TRUE(keypoints.empty());
  EXPECT_TRUE(descriptors.empty());
}

TEST(OrbExtractorTest, RejectsColourImages) {
  const cv::Mat image(480, 640, CV_8UC3, cv::Scalar(90, 90, 90));
  const OrbExtractor extractor{OrbOptions()};
  std::vector<Keypoint> keypoints;
  std::vector<uint8_t> descriptors;
  EXPECT_THROW(extractor.Extract(image, test::PinholeCamera(640, 480),
                                 &keypoints, &descriptors),
               CheckError);
}

TEST(OrbExtractorTest, RealImageCountSpreadAndLevels) {
  const std::string dir = test::VamrDeskDir();
  if (dir.empty()) GTEST_SKIP() << "no shared data at " << SLAMDB_SHARED_DATA_DIR;
  const Camera camera = test::ReadCameraYaml(dir + "/camera.yaml");
  ASSERT_TRUE(camera.HasDistortion());
  const OrbExtractor extractor{OrbOptions()};
  for (int frame : {1, 200, 500}) {
    const cv::Mat image = test::ReadVamrDeskFrame(dir, frame);
    ASSERT_FALSE(image.empty()) << frame;
    ASSERT_EQ(image.cols, camera.width);
    std::vector<Keypoint> keypoints;
    std::vector<uint8_t> descriptors;
    extractor.Extract(image, camera, &keypoints, &descriptors);
    ExpectWellFormed(extractor, image, camera, keypoints, descriptors);
    EXPECT_GE(keypoints.size(), 1350u) << "frame " << frame;
    // The desk is white and the bottom corners dark: every cell has
    // keypoints, not a uniform share.
    ExpectEvenSpread(keypoints, image.cols, image.rows, 4, 0.0);
    std::set<int> octaves;
    for (const Keypoint& kp : keypoints) octaves.insert(kp.octave);
    EXPECT_EQ(octaves.size(), 8u) << "frame " << frame;
    // Undistortion moves points (strong barrel distortion at the corners).
    double max_shift = 0;
    for (const Keypoint& kp : keypoints) {
      max_shift = std::max(max_shift, std::hypot(static_cast<double>(kp.u - kp.raw_u),
                                           static_cast<double>(kp.v - kp.raw_v)));
    }
    EXPECT_GT(max_shift, 10.0);
  }
}

// ComputeOrbDescriptor equals the one-test-at-a-time reference at any
// angle, also on an image whose row step does not fit 16 bits (the vector
// offsets take another path there).
TEST(OrbExtractorTest, DescriptorEqualsReferenceAtAnyAngleAndStep) {
  cv::RNG rng(11);
  for (const cv::Size size : {cv::Size(120, 90), cv::Size(33000, 40)}) {
    cv::Mat image(size, CV_8UC1);
    rng.fill(image, cv::RNG::UNIFORM, 0, 256);
    cv::GaussianBlur(image, image, cv::Size(5, 5), 1.5);
    for (int i = 0; i < 2000; ++i) {
      const int x = rng.uniform(kMinEdgeThreshold - 1,
                                image.cols - kMinEdgeThreshold + 1);
      const int y = rng.uniform(kMinEdgeThreshold - 1,
                                image.rows - kMinEdgeThreshold + 1);
      // Quarter turns and eighths exactly, else anywhere in [0, 360).
      const float angle = i < 8 ? 45.f * i : rng.uniform(0.f, 360.f);
      uint8_t expected[kDescriptorBytes];
      test::reference::Describe(image, x, y, angle, expected);
      for (SimdCode code : {SimdCode::kBest, SimdCode::kBaseline}) {
        uint8_t got[kDescriptorBytes];
        ComputeOrbDescriptor(image, x, y, angle, got, code);
        ASSERT_TRUE(std::equal(got, got + kDescriptorBytes, expected))
            << "size " << size << " at " << x << ", " << y << " angle " << angle
            << " code " << static_cast<int>(code);
      }
    }
  }
}

// The whole output (keypoints field by field, descriptors byte by byte)
// equals the plain reference implementation's on real images of both shared
// sequences and at several feature counts.
TEST(OrbExtractorTest, RealImagesEqualReferenceImplementation) {
  struct Sequence {
    std::string dir;
    std::vector<std::string> frames;
  };
  const std::string root = SLAMDB_SHARED_DATA_DIR;
  const std::vector<Sequence> sequences = {
      {root + "/vamr_desk",
       {"img_0001.jpg", "img_0150.jpg", "img_0300.jpg", "img_0450.jpg",
        "img_0600.jpg", "img_0736.jpg"}},
      {root + "/kitti00_200",
       {"000000.png", "000066.png", "000133.png", "000199.png"}}};
  int compared = 0;
  for (const Sequence& sequence : sequences) {
    std::ifstream probe(sequence.dir + "/camera.yaml");
    if (!probe.good()) continue;
    const Camera camera = test::ReadCameraYaml(sequence.dir + "/camera.yaml");
    for (const std::string& name : sequence.frames) {
      const cv::Mat image =
          cv::imread(sequence.dir + "/images/" + name, cv::IMREAD_GRAYSCALE);
      ASSERT_FALSE(image.empty()) << sequence.dir << "/images/" << name;
      for (int features : {1500, 400, 5000}) {
        OrbOptions options;
        options.num_features = features;
        const OrbExtractor extractor(options);
        std::vector<Keypoint> keypoints, expected_keypoints;
        std::vector<uint8_t> descriptors, expected_descriptors;
        extractor.Extract(image, camera, &keypoints, &descriptors);
        test::reference::Extract(extractor, image, camera, &expected_keypoints,
                                 &expected_descriptors);
        ASSERT_EQ(keypoints.size(), expected_keypoints.size())
            << name << " features " << features;
        for (size_t i = 0; i < keypoints.size(); ++i) {
          const Keypoint& a = keypoints[i];
          const Keypoint& b = expected_keypoints[i];
          ASSERT_TRUE(a.u == b.u && a.v == b.v && a.raw_u == b.raw_u &&
                      a.raw_v == b.raw_v && a.angle_deg == b.angle_deg &&
                      a.octave == b.octave)
              << name << " features " << features << " keypoint " << i;
        }
        ASSERT_EQ(descriptors, expected_descriptors)
            << name << " features " << features;
        ++compared;
      }
    }
  }
  if (compared == 0) GTEST_SKIP() << "no shared data at " << root;
  EXPECT_EQ(compared, 30);
}

}  // namespace
}  // namespace slamdb
