#include "io/trajectory.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "io/io_test_util.h"
#include "util/check.h"
#include "util/output_path.h"

namespace slamdb {
namespace {

using ::testing::StartsWith;
using testing_util::InputErrorOf;
using testing_util::TempDir;

TEST(TumTrajectory, WriteReadRoundTrip) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<StampedPose> poses;
  for (int i = 0; i < 50; ++i) {
    StampedPose p;
    p.timestamp = 1403715273.262143 + 0.05 * i;
    p.world_from_cam =
        Rigid3d(Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)),
                Eigen::Vector3d(10 * u(rng), 10 * u(rng), 10 * u(rng)));
    poses.push_back(p);
  }
  TempDir dir;
  const std::string path = dir.Path("traj.txt");
  WriteTumTrajectory(path, poses, "estimated\nby a test");
  EXPECT_THAT(ReadFileToString(path),
              StartsWith("# estimated\n# by a test\n# timestamp tx ty tz qx "
                         "qy qz qw\n"));
  const std::vector<StampedPose> read = ReadTumTrajectory(path);
  ASSERT_EQ(read.size(), poses.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    EXPECT_NEAR(read[i].timestamp, poses[i].timestamp, 1e-6);
    EXPECT_LT((read[i].world_from_cam.translation -
               poses[i].world_from_cam.translation)
                  .norm(),
              1e-8);
    // The same quaternion (not only the same rotation): %.9f keeps 9 digits.
    EXPECT_LT((read[i].world_from_cam.rotation.coeffs() -
               poses[i].world_from_cam.rotation.coeffs())
                  .norm(),
              1e-8);
  }
}

TEST(TumTrajectory, ReadsCommentsAndNormalizes) {
  TempDir dir;
  const std::string path = dir.Write("gt.txt",
                                     "# ground truth\n"
                                     "\n"
                                     "1.0 1 2 3 0 0 0 2\n"
                                     "  2.5\t4 5 6  0 0 3 4  \r\n");
  const std::vector<StampedPose> poses = ReadTumTrajectory(path);
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[0].timestamp, 1.0);
  EXPECT_EQ(poses[0].world_from_cam.translation, Eigen::Vector3d(1, 2, 3));
  EXPECT_DOUBLE_EQ(poses[0].world_from_cam.rotation.w(), 1.0);
  EXPECT_EQ(poses[1].timestamp, 2.5);
  EXPECT_DOUBLE_EQ(poses[1].world_from_cam.rotation.z(), 0.6);
  EXPECT_DOUBLE_EQ(poses[1].world_from_cam.rotation.w(), 0.8);
  EXPECT_DOUBLE_EQ(poses[1].world_from_cam.rotation.norm(), 1.0);
}

TEST(TumTrajectory, ErrorsNameFileAndLine) {
  TempDir dir;
  auto error_of = [&dir](const std::string& bad_line) {
    const std::string path =
        dir.Write("t.txt", "# header\n1.0 0 0 0 0 0 0 1\n" + bad_line + "\n");
    return InputErrorOf([&] { ReadTumTrajectory(path); });
  };
  const std::string where = dir.Path("t.txt") + ":3: ";
  EXPECT_EQ(
      error_of("2.0 0 0 0 0 0 1"),
      where + "expected 8 fields 'timestamp tx ty tz qx qy qz qw', got 7");
  EXPECT_EQ(
      error_of("2.0 0 0 0 0 0 0 1 5"),
      where + "expected 8 fields 'timestamp tx ty tz qx qy qz qw', got 9");
  EXPECT_EQ(error_of("2.0 abc 0 0 0 0 0 1"),
            where + "field 2: expected a finite number, got 'abc'");
  EXPECT_EQ(error_of("2.0 0 0 nan 0 0 0 1"),
            where + "field 4: expected a finite number, got 'nan'");
  EXPECT_EQ(error_of("inf 0 0 0 0 0 0 1"),
            where + "field 1: expected a finite number, got 'inf'");
  EXPECT_EQ(error_of("2.0 0 0 0 0 0 0 0"),
            where + "quaternion has zero length");
  EXPECT_EQ(error_of("1.0 0 0 0 0 0 0 1"),
            where + "timestamp 1.0 is not after the previous one (line 2)");
  EXPECT_EQ(error_of("0.5 0 0 0 0 0 0 1"),
            where + "timestamp 0.5 is not after the previous one (line 2)");
  const std::string missing = dir.Path("none.txt");
  EXPECT_EQ(InputErrorOf([&] { ReadTumTrajectory(missing); }),
            missing + ": no such file");
}

TEST(TumTrajectory, WritingANonFinitePoseIsABug) {
  TempDir dir;
  StampedPose p;
  p.world_from_cam.translation.x() = std::nan("");
  EXPECT_THROW(WriteTumTrajectory(dir.Path("t.txt"), {p}), CheckError);
  EXPECT_FALSE(PathExists(dir.Path("t.txt")));
}

}  // namespace
}  // namespace slamdb
