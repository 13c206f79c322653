#include "synth/compose.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "synth/sequence_lookup.h"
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

TEST(ComposeRangesTest, ParsesForwardAndBackwardRanges) {
  const std::vector<ComposeRange> r =
      ParseComposeRanges("0:389,388:0, 1:389 ,7:7");
  ASSERT_EQ(r.size(), 4u);
  EXPECT_EQ(r[0].first, 0);
  EXPECT_EQ(r[0].last, 389);
  EXPECT_FALSE(r[0].backward());
  EXPECT_EQ(r[0].size(), 390);
  EXPECT_EQ(r[1].first, 388);
  EXPECT_EQ(r[1].last, 0);
  EXPECT_TRUE(r[1].backward());
  EXPECT_EQ(r[1].size(), 389);
  EXPECT_EQ(r[2].text, "1:389");
  EXPECT_EQ(r[3].size(), 1);
  EXPECT_FALSE(r[3].backward());
}

TEST(ComposeRangesTest, MalformedRangesNameTheRange) {
  for (const std::string bad :
       {"5", "a:b", "-1:3", "3:-1", "1:2:3", ":4", "4:", "1.5:3",
        "0:99999999999"}) {
    const std::string message =
        InputErrorOf([&] { ParseComposeRanges("0:1," + bad); });
    EXPECT_NE(message.find("range '" + bad + "'"), std::string::npos)
        << "range '" << bad << "' gave: '" << message << "'";
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
  for (const std::string bad : {"", " ", "0:3,", "0:3,,4:5", ",0:3"}) {
    const std::string message = InputErrorOf([&] { ParseComposeRanges(bad); });
    EXPECT_NE(message.find("ranges '" + bad + "'"), std::string::npos)
        << "ranges '" << bad << "' gave: '" << message << "'";
  }
}

TEST(ComposeRangesTest, RangesOutsideTheSequenceNameRangeAndFrameCount) {
  EXPECT_EQ(InputErrorOf([] {
              ValidateComposeRanges(ParseComposeRanges("0:11,11:0"), 12);
            }),
            "");
  const std::string high = InputErrorOf(
      [] { ValidateComposeRanges(ParseComposeRanges("0:11,12:3"), 12); });
  EXPECT_EQ(high,
            "range '12:3': frame 12 is outside the sequence (12 frames, "
            "0..11)");
  const std::string forward = InputErrorOf(
      [] { ValidateComposeRanges(ParseComposeRanges("0:12"), 12); });
  EXPECT_NE(forward.find("range '0:12'"), std::string::npos) << forward;
  EXPECT_NE(forward.find("12 frames"), std::string::npos) << forward;
}

TEST(ComposePlanTest, ConcatenatesRangesAtTheFramePeriod) {
  const std::vector<ComposeRange> ranges = ParseComposeRanges("0:3,2:0,1:2");
  const double t0 = 100.5, period = 1.0 / 30;
  const std::vector<ComposedFrame> plan = PlanComposition(ranges, t0, period);
  const std::vector<int> sources = {0, 1, 2, 3, 2, 1, 0, 1, 2};
  const std::vector<int> range_of = {0, 0, 0, 0, 1, 1, 1, 2, 2};
  ASSERT_EQ(plan.size(), sources.size());
  for (size_t k = 0; k < plan.size(); ++k) {
    EXPECT_EQ(plan[k].source_index, sources[k]) << k;
    EXPECT_EQ(plan[k].range, range_of[k]) << k;
    EXPECT_NEAR(plan[k].timestamp, t0 + k * period, 0.5e-6) << k;
    // Microsecond-rounded, as rgb.txt writes it.
    EXPECT_DOUBLE_EQ(plan[k].timestamp,
                     std::round(plan[k].timestamp * 1e6) / 1e6);
    if (k > 0) {
      EXPECT_GT(plan[k].timestamp, plan[k - 1].timestamp);
    }
  }
  EXPECT_TRUE(PlanComposition({}, t0, period).empty());
  EXPECT_THROW(PlanComposition(ranges, t0, 0), CheckError);
}

TEST(ComposeLookupTest, FramePeriodPrefersFpsWhenItAgrees) {
  const std::vector<double> times = {0, 0.033333, 0.066667, 0.1};
  EXPECT_DOUBLE_EQ(FramePeriod(times, 30.0, "seq"), 1.0 / 30);
  // fps disagrees: the median step.
  EXPECT_NEAR(FramePeriod({0, 0.1, 0.2, 0.35}, 30.0, "seq"), 0.1, 1e-12);
  EXPECT_NEAR(FramePeriod({0, 0.1, 0.2}, std::nullopt, "seq"), 0.1, 1e-12);
  EXPECT_DOUBLE_EQ(FramePeriod({5}, 20.0, "seq"), 0.05);
  const std::string message =
      InputErrorOf([] { FramePeriod({5}, std::nullopt, "seq_dir"); });
  EXPECT_NE(message.find("seq_dir"), std::string::npos) << message;
  EXPECT_DOUBLE_EQ(GroundTruthTolerance(1.0 / 30), 1e-3);
  EXPECT_DOUBLE_EQ(GroundTruthTolerance(0.002), 0.0005);
}

TEST(ComposeLookupTest, GroundTruthFindsRowsWithinTheTolerance) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("slamdb_compose_gt_" +
                             std::to_string(::getpid()) + ".txt"))
                               .string();
  {
    std::ofstream f(path);
    f << "# t tx ty tz qx qy qz qw\n"
         "0.0 0 0 0 0 0 0 1\n"
         "0.1 1 0 0 0 0 0 1\n"
         "0.2 2 0 0 0 0 0 1\n"
         "0.3 3 0 0 0 0 0 1\n";
  }
  const GroundTruthLookup gt(path, /*t_end=*/0.25, /*tolerance=*/1e-3);
  std::filesystem::remove(path);
  ASSERT_EQ(gt.rows().size(), 3u);  // 0.3 is after t_end.
  const StampedPose* p = gt.Find(0.1005);
  ASSERT_NE(p, nullptr);
  EXPECT_DOUBLE_EQ(p->world_from_cam.translation.x(), 1);
  EXPECT_EQ(gt.Find(0.102), nullptr);
  EXPECT_EQ(gt.Find(0.3), nullptr);
  EXPECT_TRUE(GroundTruthLookup("", 1, 1e-3).empty());
}

}  // namespace
}  // namespace slamdb
