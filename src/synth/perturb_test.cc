#include "synth/perturb.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "synth/texture.h"
#include "util/check.h"

namespace slamdb {
namespace {

// The InputError message of `f()`, or "" when it did not throw one.
template <typename F>
std::string InputErrorOf(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(PerturbSpecTest, ParsesKindsRangesAndDefaults) {
  const PerturbSpec a = ParsePerturbSpec("standby:0:20");
  EXPECT_EQ(a.kind, PerturbKind::kStandby);
  EXPECT_EQ(a.first, 0);
  EXPECT_EQ(a.count, 20);
  EXPECT_DOUBLE_EQ(a.param, 0.3);
  const PerturbSpec b = ParsePerturbSpec("rotation:12:30:20");
  EXPECT_EQ(b.kind, PerturbKind::kRotation);
  EXPECT_DOUBLE_EQ(b.param, 20);
  EXPECT_DOUBLE_EQ(ParsePerturbSpec("blur:1:2").param, 6);
  EXPECT_DOUBLE_EQ(ParsePerturbSpec("dark:1:2").param, 0.15);
  EXPECT_DOUBLE_EQ(ParsePerturbSpec("noise:1:2").param, 25);
  EXPECT_DOUBLE_EQ(ParsePerturbSpec("occlusion:1:2").param, 0.8);
  EXPECT_DOUBLE_EQ(ParsePerturbSpec("object:1:2:0.5").param, 0.5);
  EXPECT_TRUE(PerturbKindInserts(PerturbKind::kRotation));
  EXPECT_FALSE(PerturbKindInserts(PerturbKind::kObject));
}

TEST(PerturbSpecTest, BadSpecsNameTheSpec) {
  for (const std::string bad :
       {"blur:x:3", "teleport:1:2", "blur:1:0", "blur:1:-2", "blur:1:2:abc",
        "blur:1", "blur::3", "blur:1:2:3:4", "rotation:0:5:95", "dark:1:2:1.5",
        "occlusion:1:2:0", "noise:1:2:nan", "standby:-1:3", ""}) {
    const std::string message = InputErrorOf([&] { ParsePerturbSpec(bad); });
    EXPECT_NE(message.find("'" + bad + "'"), std::string::npos)
        << "spec '" << bad << "' gave: '" << message << "'";
  }
}

std::vector<PerturbSpec> Specs(const std::vector<std::string>& texts) {
  std::vector<PerturbSpec> specs;
  for (const std::string& t : texts) specs.push_back(ParsePerturbSpec(t));
  return specs;
}

TEST(PerturbSpecTest, ValidatesRangesAndOverlaps) {
  const int n = 60;
  EXPECT_NO_THROW(
      ValidatePerturbSpecs(Specs({"standby:0:20", "rotation:20:10", "blur:20:5",
                                  "dark:25:5", "object:55:5"}),
                           n));
  // Range outside the sequence, insertion point past the end.
  auto message = [&](const std::vector<std::string>& texts) {
    return InputErrorOf([&] { ValidatePerturbSpecs(Specs(texts), n); });
  };
  EXPECT_NE(message({"blur:55:10"}).find("'blur:55:10'"), std::string::npos);
  EXPECT_NE(message({"standby:60:2"}).find("'standby:60:2'"),
            std::string::npos);
  // Overlaps name the later spec and the one it overlaps.
  const std::string overlap = message({"blur:10:5", "dark:14:3"});
  EXPECT_NE(overlap.find("'dark:14:3'"), std::string::npos);
  EXPECT_NE(overlap.find("'blur:10:5'"), std::string::npos);
  EXPECT_NE(message({"blur:10:5", "rotation:12:4"}).find("'rotation:12:4'"),
            std::string::npos);
  EXPECT_NE(message({"standby:3:2", "rotation:3:4"}).find("'rotation:3:4'"),
            std::string::npos);
  EXPECT_EQ(message({"blur:10:5", "dark:15:3", "rotation:10:3"}), "");
}

TEST(PerturbPlanTest, InsertedFramesShiftLaterFrames) {
  const std::vector<double> times = {0.0, 0.1, 0.2, 0.3, 0.4};
  const std::vector<PerturbSpec> specs =
      Specs({"standby:2:3", "blur:3:2", "rotation:0:1"});
  ValidatePerturbSpecs(specs, 5);
  const std::vector<PlannedFrame> plan = PlanPerturbation(specs, times, 0.1);
  // rotation before 0 (1 frame), 0, 1, standby x3 before 2, 2, 3 blur, 4 blur.
  const std::vector<int> source = {0, 0, 1, 2, 2, 2, 2, 3, 4};
  const std::vector<int> spec = {2, -1, -1, 0, 0, 0, -1, 1, 1};
  const std::vector<int> step = {0, 0, 0, 0, 1, 2, 0, 0, 1};
  ASSERT_EQ(plan.size(), source.size());
  for (size_t k = 0; k < plan.size(); ++k) {
    EXPECT_EQ(plan[k].source_index, source[k]) << k;
    EXPECT_EQ(plan[k].spec, spec[k]) << k;
    EXPECT_EQ(plan[k].step, step[k]) << k;
    EXPECT_DOUBLE_EQ(plan[k].timestamp, ShiftedTimestamp(0.1 * k, 0)) << k;
  }
}

cv::Mat TestImage() { return MakeProceduralTexture(200, 150, 5); }

TEST(PerturbImageTest, OcclusionIsAFlatBandOfTheFraction) {
  const cv::Mat image = TestImage();
  const cv::Mat out = ApplyOcclusion(image, 0.8);
  cv::Scalar mean, stddev;
  cv::meanStdDev(out.colRange(0, 160), mean, stddev);
  EXPECT_EQ(stddev[0], 0.0);
  EXPECT_EQ(
      cv::norm(out.colRange(160, 200), image.colRange(160, 200), cv::NORM_INF),
      0.0);
}

TEST(PerturbImageTest, DarkAndNoiseHaveTheirStatistics) {
  const cv::Mat image(120, 160, CV_8UC1, cv::Scalar(120));
  cv::Scalar mean, stddev;
  cv::meanStdDev(ApplyDark(image, 0.15, 1), mean, stddev);
  EXPECT_NEAR(mean[0], 18.0, 0.5);
  EXPECT_NEAR(stddev[0], 2.0, 0.3);
  cv::meanStdDev(ApplyNoise(image, 25, 1), mean, stddev);
  EXPECT_NEAR(mean[0], 120.0, 1.0);
  EXPECT_NEAR(stddev[0], 25.0, 1.5);
  // Deterministic for a seed, different across seeds.
  EXPECT_EQ(cv::norm(ApplyNoise(image, 25, 1), ApplyNoise(image, 25, 1),
                     cv::NORM_INF),
            0.0);
  EXPECT_GT(cv::norm(ApplyNoise(image, 25, 1), ApplyNoise(image, 25, 2),
                     cv::NORM_INF),
            0.0);
}

TEST(PerturbImageTest, BlurRemovesFineDetail) {
  const cv::Mat image = TestImage();
  auto gradient_energy = [](const cv::Mat& m) {
    cv::Mat gx;
    cv::Sobel(m, gx, CV_32F, 1, 0);
    return cv::norm(gx, cv::NORM_L2SQR);
  };
  EXPECT_LT(gradient_energy(ApplyBlur(image, 6)), 0.1 * gradient_energy(image));
}

TEST(PerturbImageTest, ObjectMovesAcrossTheView) {
  const cv::Mat image(100, 200, CV_8UC1, cv::Scalar(0));
  const cv::Mat texture(40, 40, CV_8UC1, cv::Scalar(255));
  // Centred at x = -20 + 240 * progress, y = 50.
  const cv::Mat mid = ApplyObject(image, texture, 0.5);
  EXPECT_EQ(cv::countNonZero(mid), 1600);
  EXPECT_EQ(cv::countNonZero(mid(cv::Rect(80, 30, 40, 40))), 1600);
  const cv::Mat entering = ApplyObject(image, texture, 0.125);  // x = 10
  EXPECT_EQ(cv::countNonZero(entering), 30 * 40);
  EXPECT_EQ(cv::countNonZero(ApplyObject(image, texture, 0.0)), 0);
}

}  // namespace
}  // namespace slamdb
