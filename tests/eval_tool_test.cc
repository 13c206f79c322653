// Runs the built slamdb_eval on the real ground truths, on transformed and
// noisy copies of them, on malformed input and on a database written through
// the db API.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "geometry/rigid3.h"

#include "db/database.h"
#include "test_paths.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;

struct Pose {
  double timestamp;
  Rigid3d world_from_cam;
};

struct ToolRun {
  int exit_code = -1;
  std::string out;
  std::string err;
};

std::string ToolPath() {
  return std::string(SLAMDB_TOOLS_DIR) + "/slamdb_eval";
}

std::string Slurp(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Minimal TUM reader of the test's own (the tool uses io/trajectory.h).
std::vector<Pose> ReadTum(const fs::path& path) {
  std::vector<Pose> poses;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    double t, x, y, z, qx, qy, qz, qw;
    if (!(s >> t >> x >> y >> z >> qx >> qy >> qz >> qw)) continue;
    poses.push_back(
        {t, Rigid3d(Eigen::Quaterniond(qw, qx, qy, qz), {x, y, z})});
  }
  return poses;
}

void WriteTum(const fs::path& path, const std::vector<Pose>& poses) {
  std::ofstream out(path);
  out.precision(17);
  out << "# timestamp tx ty tz qx qy qz qw\n";
  for (const Pose& p : poses) {
    const Eigen::Vector3d& t = p.world_from_cam.translation;
    const Eigen::Quaterniond& q = p.world_from_cam.rotation;
    out << p.timestamp << ' ' << t.x() << ' ' << t.y() << ' ' << t.z() << ' '
        << q.x() << ' ' << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
  }
}

// The number after "key": in `json`, searching from `from`; nullopt for null.
std::optional<double> JsonNumber(const std::string& json,
                                 const std::string& key, size_t from = 0) {
  const std::string needle = "\"" + key + "\":";
  const size_t at = json.find(needle, from);
  EXPECT_NE(at, std::string::npos) << "no key " << key << " in " << json;
  if (at == std::string::npos) return std::nullopt;
  std::istringstream s(json.substr(at + needle.size()));
  std::string token;
  s >> token;
  if (!token.empty() && token.back() == ',') token.pop_back();
  if (token == "null") return std::nullopt;
  return std::stod(token);
}

Sim3d MakeSim3(double scale, double angle, const Eigen::Vector3d& axis,
               const Eigen::Vector3d& translation) {
  Sim3d s;
  s.scale = scale;
  s.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis.normalized()));
  s.translation = translation;
  return s;
}

Rigid3d TransformPose(const Sim3d& s, const Rigid3d& world_from_cam) {
  return Rigid3d(s.rotation * world_from_cam.rotation,
                 s * world_from_cam.translation);
}

// RMS distance of the positions to their centroid.
double RmsSpread(const std::vector<Pose>& poses) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Pose& p : poses) mean += p.world_from_cam.translation;
  mean /= poses.size();
  double sq = 0;
  for (const Pose& p : poses)
    sq += (p.world_from_cam.translation - mean).squaredNorm();
  return std::sqrt(sq / poses.size());
}

class EvalToolTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("slamdb_eval_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    ASSERT_TRUE(fs::exists(ToolPath())) << ToolPath();
  }
  void TearDown() override { fs::remove_all(dir_); }

  ToolRun Run(const std::string& args) const {
    const fs::path out = dir_ / "stdout.txt";
    const fs::path err = dir_ / "stderr.txt";
    const std::string command = "'" + ToolPath() + "' " + args + " >'" +
                                out.string() + "' 2>'" + err.string() + "'";
    const int status = std::system(command.c_str());
    ToolRun run;
    run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    run.out = Slurp(out);
    run.err = Slurp(err);
    return run;
  }

  // groundtruth.txt of every shared sequence; empty when the data is absent.
  static std::vector<fs::path> SharedGroundTruths() {
    std::vector<fs::path> files;
    const fs::path root = SLAMDB_SHARED_DATA_DIR;
    if (!fs::is_directory(root)) return files;
    for (const auto& entry : fs::directory_iterator(root)) {
      if (fs::is_regular_file(entry.path() / "groundtruth.txt")) {
        files.push_back(entry.path() / "groundtruth.txt");
      }
    }
    std::sort(files.begin(), files.end());
    return files;
  }

  fs::path dir_;
};

TEST_F(EvalToolTest, GroundTruthAgainstItselfHasZeroErrorAndScaleOne) {
  const std::vector<fs::path> gts = SharedGroundTruths();
  if (gts.empty()) GTEST_SKIP() << "no sequences in " << SLAMDB_SHARED_DATA_DIR;
  for (const fs::path& gt : gts) {
    SCOPED_TRACE(gt.string());
    const size_t n = ReadTum(gt).size();
    const ToolRun run = Run("--gt '" + gt.string() + "' --trajectory '" +
                            gt.string() + "' --json");
    ASSERT_EQ(run.exit_code, 0) << run.err;
    EXPECT_EQ(JsonNumber(run.out, "frames"), static_cast<double>(n));
    EXPECT_EQ(JsonNumber(run.out, "matched"), static_cast<double>(n));
    EXPECT_LT(JsonNumber(run.out, "ate_rmse_m").value_or(1), 1e-9);
    EXPECT_LT(JsonNumber(run.out, "ate_max_m").value_or(1), 1e-9);
    EXPECT_NEAR(JsonNumber(run.out, "scale").value_or(0), 1.0, 1e-9);
    EXPECT_LT(JsonNumber(run.out, "rpe_trans_rmse_m").value_or(1), 1e-9);
    // A trajectory file says nothing about unposed frames.
    EXPECT_FALSE(JsonNumber(run.out, "online_tcr").has_value());
    EXPECT_FALSE(JsonNumber(run.out, "overall_tcr").has_value());
    EXPECT_FALSE(JsonNumber(run.out, "maps_at_end").has_value());
    EXPECT_FALSE(JsonNumber(run.out, "ate_recovered_rmse_m").has_value());

    // The table is the default output.
    const ToolRun table =
        Run("--gt '" + gt.string() + "' --trajectory '" + gt.string() + "'");
    ASSERT_EQ(table.exit_code, 0) << table.err;
    EXPECT_NE(table.out.find("ATE [m]"), std::string::npos) << table.out;
  }
}

TEST_F(EvalToolTest, NoisySim3CopyRecoversTheNoiseLevel) {
  const std::vector<fs::path> gts = SharedGroundTruths();
  if (gts.empty()) GTEST_SKIP() << "no sequences in " << SLAMDB_SHARED_DATA_DIR;
  const Sim3d est_from_gt = MakeSim3(0.3, 2.0, {0.3, -1, 0.6}, {5, -3, 1});
  for (const fs::path& gt : gts) {
    SCOPED_TRACE(gt.string());
    const std::vector<Pose> poses = ReadTum(gt);
    const double n = poses.size();
    // Noise at 1% of the trajectory's extent, in ground-truth units.
    const double sigma = 0.01 * RmsSpread(poses);
    std::mt19937 rng(2024);
    std::normal_distribution<double> noise(0.0, sigma);
    std::vector<Pose> est;
    for (const Pose& p : poses) {
      Rigid3d noisy = p.world_from_cam;
      noisy.translation += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      est.push_back({p.timestamp, TransformPose(est_from_gt, noisy)});
    }
    const fs::path est_path = dir_ / "estimate.txt";
    WriteTum(est_path, est);
    const ToolRun run = Run("--gt '" + gt.string() + "' --trajectory '" +
                            est_path.string() + "' --json");
    ASSERT_EQ(run.exit_code, 0) << run.err;
    EXPECT_EQ(JsonNumber(run.out, "matched"), n);
    const std::optional<double> rmse = JsonNumber(run.out, "ate_rmse_m");
    ASSERT_TRUE(rmse.has_value());
    // RMSE^2 / sigma^2 ~ chi^2(3n - 7) / n: within four standard deviations
    // of its mean.
    const double dof = 3 * n - 7;
    EXPECT_NEAR(*rmse * *rmse / (sigma * sigma), dof / n,
                4 * std::sqrt(2 * dof) / n)
        << "ATE RMSE " << *rmse << ", sigma " << sigma;
    EXPECT_NEAR(JsonNumber(run.out, "scale").value_or(0), 1 / est_from_gt.scale,
                0.01 / est_from_gt.scale);

    // SE(3) cannot undo a scale of 0.3: far worse than the noise.
    const ToolRun se3 = Run("--gt '" + gt.string() + "' --trajectory '" +
                            est_path.string() + "' --json --se3");
    ASSERT_EQ(se3.exit_code, 0) << se3.err;
    EXPECT_EQ(JsonNumber(se3.out, "scale"), 1.0);
    EXPECT_GT(JsonNumber(se3.out, "ate_rmse_m").value_or(0), 10 * *rmse);
  }
}

TEST_F(EvalToolTest, BadInputGivesOneLineNamingTheFile) {
  const std::vector<fs::path> gts = SharedGroundTruths();
  if (gts.empty()) GTEST_SKIP() << "no sequences in " << SLAMDB_SHARED_DATA_DIR;
  const fs::path& gt = gts.front();
  const fs::path bad = dir_ / "malformed_gt.txt";
  {
    std::ofstream out(bad);
    out << Slurp(gt) << "12.5 1.0 2.0 oops 0 0 0 1\n";
  }
  const auto expect_one_line_naming = [](const ToolRun& run,
                                         const std::string& name) {
    EXPECT_NE(run.exit_code, 0);
    EXPECT_TRUE(run.out.empty()) << run.out;
    ASSERT_FALSE(run.err.empty());
    EXPECT_EQ(run.err.find('\n'), run.err.size() - 1) << run.err;
    EXPECT_NE(run.err.find(name), std::string::npos) << run.err;
  };
  expect_one_line_naming(
      Run("--gt '" + bad.string() + "' --trajectory '" + gt.string() + "'"),
      bad.string());
  expect_one_line_naming(
      Run("--gt '" + gt.string() + "' --trajectory '" + bad.string() + "'"),
      bad.string());
  const fs::path missing = dir_ / "missing.txt";
  expect_one_line_naming(
      Run("--gt '" + missing.string() + "' --trajectory '" + gt.string() + "'"),
      missing.string());
  expect_one_line_naming(
      Run("--gt '" + gt.string() + "' --db '" + missing.string() + "'"),
      missing.string());
  // Usage errors: both or neither estimate, a bad number.
  const ToolRun both = Run("--gt '" + gt.string() + "' --trajectory '" +
                           gt.string() + "' --db '" + gt.string() + "'");
  EXPECT_EQ(both.exit_code, 2);
  expect_one_line_naming(both, "--db");
  const ToolRun neither = Run("--gt '" + gt.string() + "'");
  EXPECT_EQ(neither.exit_code, 2);
  expect_one_line_naming(neither, "--trajectory");
  const ToolRun bad_delta = Run("--gt '" + gt.string() + "' --trajectory '" +
                                gt.string() + "' --rpe-delta -1");
  EXPECT_EQ(bad_delta.exit_code, 2);
  expect_one_line_naming(bad_delta, "--rpe-delta");
}

TEST_F(EvalToolTest, DatabaseRunGivesTcrAndPerMapAte) {
  // 200 frames at 20 Hz on a synthetic path. Frames 0-9 lost before any map;
  // 10-99 tracked in map 1 (est = a * gt); 100-109 lost, then 100-104
  // recovered into map 1 (displaced by 5 cm in ground-truth units), 105-107
  // unrecoverable, 108-109 still lost; 110-199 tracked in map 2 (est = b * gt).
  std::vector<Pose> gt;
  for (int k = 0; k < 200; ++k) {
    const double t = 50.0 + k * 0.05;
    gt.push_back(
        {t, Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(
                        0.1 * t, Eigen::Vector3d(0, 1, 1).normalized())),
                    Eigen::Vector3d(2 * std::cos(0.2 * t), std::sin(0.3 * t),
                                    0.1 * t))});
  }
  const fs::path gt_path = dir_ / "gt.txt";
  WriteTum(gt_path, gt);
  const Sim3d a = MakeSim3(0.5, 0.7, {1, 0, 0}, {1, 2, 3});
  const Sim3d b = MakeSim3(4.0, -1.5, {0, 0, 1}, {-2, 0, 5});

  const fs::path db_path = dir_ / "run.db";
  {
    Database db(db_path.string(), Database::Mode::kCreate);
    RunInfo run;
    run.program_version = "eval_tool_test";
    db.WriteRun(run);
    Camera camera;
    camera.width = 640;
    camera.height = 480;
    camera.fx = camera.fy = 500;
    camera.cx = 320;
    camera.cy = 240;
    const camera_t camera_id = db.WriteCamera(camera);
    db.WriteMap({1, 10, MapReason::kInit});
    db.WriteMap({2, 110, MapReason::kReinit});
    for (int k = 0; k < 200; ++k) {
      FrameRecord f;
      f.frame_id = k;
      f.camera_id = camera_id;
      f.timestamp = gt[k].timestamp;
      f.image_path = "images/" + std::to_string(k) + ".png";
      if (k < 10 || (k >= 100 && k < 110)) {
        f.status = FrameStatus::kLost;
        f.reason = k < 10 ? FailureReason::kNotInitialized
                          : FailureReason::kTrackingFailed;
      } else {
        f.status = FrameStatus::kTracked;
        f.reason = FailureReason::kNone;
        f.map_id = k < 100 ? 1 : 2;
        f.cam_from_world =
            TransformPose(k < 100 ? a : b, gt[k].world_from_cam).Inverse();
      }
      db.WriteFrame(f);
    }
    for (int k = 100; k < 105; ++k) {
      Rigid3d displaced = gt[k].world_from_cam;
      displaced.translation +=
          0.05 * Eigen::Vector3d(std::cos(k), std::sin(k), 0);
      db.UpdateFrameRecovered(k, 1, TransformPose(a, displaced).Inverse(), 3.0,
                              false);
    }
    for (int k = 105; k < 108; ++k) {
      db.UpdateFrameUnrecoverable(k, FailureReason::kPnpFailed, 2.0);
    }
  }

  const ToolRun run = Run("--gt '" + gt_path.string() + "' --db '" +
                          db_path.string() + "' --json");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(JsonNumber(run.out, "frames"), 200.0);
  EXPECT_EQ(JsonNumber(run.out, "matched"), 185.0);
  EXPECT_EQ(JsonNumber(run.out, "tracked"), 180.0);
  EXPECT_EQ(JsonNumber(run.out, "recovered"), 5.0);
  EXPECT_NEAR(JsonNumber(run.out, "online_tcr").value_or(0), 180.0 / 200,
              1e-12);
  EXPECT_NEAR(JsonNumber(run.out, "overall_tcr").value_or(0), 185.0 / 200,
              1e-12);
  // Two maps, never merged: both are there at the end.
  EXPECT_EQ(JsonNumber(run.out, "maps_at_end"), 2.0);
  EXPECT_EQ(JsonNumber(run.out, "merges"), 0.0);
  EXPECT_EQ(JsonNumber(run.out, "loops"), 0.0);
  // The five displaced recovered frames (5 cm each) move map 1's fit by at
  // most 5 * 5 cm / 95 frames in translation (rotation and scale likewise),
  // so their error stays within 1 cm of 5 cm; every other frame is exact up to
  // that shift.
  const std::optional<double> recovered =
      JsonNumber(run.out, "ate_recovered_rmse_m");
  ASSERT_TRUE(recovered.has_value());
  EXPECT_NEAR(*recovered, 0.05, 0.01);
  const std::optional<double> ate = JsonNumber(run.out, "ate_rmse_m");
  ASSERT_TRUE(ate.has_value());
  EXPECT_LT(*ate, *recovered);
  // Map 1 has the most matched poses (95 against 90): its scale is reported.
  EXPECT_NEAR(JsonNumber(run.out, "scale").value_or(0), 1 / a.scale,
              0.01 / a.scale);

  const size_t maps = run.out.find("\"maps\"");
  ASSERT_NE(maps, std::string::npos);
  const size_t map2 = run.out.find("\"map_id\": 2", maps);
  ASSERT_NE(map2, std::string::npos) << run.out;
  EXPECT_EQ(JsonNumber(run.out, "map_id", maps), 1.0);
  EXPECT_EQ(JsonNumber(run.out, "matched", maps), 95.0);
  EXPECT_EQ(JsonNumber(run.out, "matched", map2), 90.0);
  EXPECT_NEAR(JsonNumber(run.out, "scale", map2).value_or(0), 1 / b.scale,
              1e-9);
  EXPECT_LT(JsonNumber(run.out, "ate_rmse_m", map2).value_or(1), 1e-9);
  EXPECT_EQ(JsonNumber(run.out, "ate_frame_range_rmse_m"), std::nullopt);

  // --frames: the same alignment, the poses of those frames alone. Frames
  // 100-104 are exactly the recovered ones; 100-109 adds only poseless
  // frames; 110-199 is map 2, exact.
  const ToolRun recovered_range =
      Run("--gt '" + gt_path.string() + "' --db '" + db_path.string() +
          "' --json --frames 100:109");
  ASSERT_EQ(recovered_range.exit_code, 0) << recovered_range.err;
  EXPECT_EQ(JsonNumber(recovered_range.out, "ate_frame_range_rmse_m"), recovered);
  const ToolRun map2_range = Run("--gt '" + gt_path.string() + "' --db '" +
                                 db_path.string() + "' --json --frames 110:199");
  ASSERT_EQ(map2_range.exit_code, 0) << map2_range.err;
  EXPECT_LT(JsonNumber(map2_range.out, "ate_frame_range_rmse_m").value_or(1), 1e-9);
  const ToolRun table = Run("--gt '" + gt_path.string() + "' --db '" +
                            db_path.string() + "' --frames 0:9");
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("ATE 0:9        n/a (no aligned pose)"), std::string::npos)
      << table.out;
  for (const std::string bad : {"9:0", "-1:5", "5", "a:b", "3:"}) {
    const ToolRun r = Run("--gt '" + gt_path.string() + "' --db '" +
                          db_path.string() + "' --frames " + bad);
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_NE(r.err.find("--frames"), std::string::npos) << r.err;
  }
  const ToolRun trajectory = Run("--gt '" + gt_path.string() + "' --trajectory '" +
                                 gt_path.string() + "' --frames 0:9");
  EXPECT_EQ(trajectory.exit_code, 2);
  EXPECT_NE(trajectory.err.find("--frames requires --db"), std::string::npos)
      << trajectory.err;
}

}  // namespace
}  // namespace slamdb
