// Loop closing end to end (issue 17's "a loop that drifts"): slamdb_synth
// renders a room circled twice by an outward-looking camera (1,500 frames,
// 360x270, exact ground truth; at this size forward tracking drifts by
// about 2% of a lap). slamdb_run --sequential twice, with --no-loop-closing
// (no correction, nor the global BA after it) and without (the default),
// checking that --no-loop-closing is stored with the run's configuration:
// the premise, that
// forward tracking alone drifts by at least 1% of the path by the time the
// camera comes back, and the result, that the loop is detected and corrected
// and the ATE of all frames under one Sim(3) falls by at least 2x.
#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "db/database.h"
#include "geometry/align.h"
#include "io/trajectory.h"
#include "summary_json.h"
#include "temp_dir_test.h"
#include "test_paths.h"
#include "test_util.h"

namespace slamdb {
namespace {

constexpr int kFrames = 1500;
constexpr int kLapFrames = 750;  // slamdb_synth --loop: 25 s per lap at 30 fps.

class LoopClosingTest : public TempDirTest {
 protected:
  LoopClosingTest() : TempDirTest("slamdb_loop_closing_test_") {}

  // slamdb_run --sequential on the room, correcting loops or not; its summary.
  std::map<std::string, std::string> Run(bool correct_loops, const std::string& db) {
    const std::string seq = Path("room");
    const CommandResult r = RunSlamdbTool(
        "slamdb_run", "--dataset " + seq + " --db " + Path(db) + " --gt " + seq +
                          "/groundtruth.txt --sequential" +
                          (correct_loops ? "" : " --no-loop-closing") + " --summary-json " +
                          Path(db + ".json"));
    EXPECT_EQ(r.exit_code, 0) << r.output;
    std::cout << r.output;
    return ReadSummaryJson(Path(db + ".json"));
  }

  // The loop gap of a run: after one Sim(3) of every posed frame onto the
  // ground truth, |s R (c(k + lap) - c(k)) - (g(k + lap) - g(k))| for the
  // frames k of the first 200 after the first tracked one (+20), as a share
  // of a lap's true path; the median. How far the camera's estimate is from
  // where it was when the true camera is back at the same place.
  double MedianLoopGap(const std::string& db_path) {
    const std::vector<StampedPose> gt = ReadTumTrajectory(Path("room") + "/groundtruth.txt");
    EXPECT_EQ(gt.size(), static_cast<size_t>(kFrames));
    const Database db(Path(db_path), Database::Mode::kReadOnly);
    std::map<frame_t, Eigen::Vector3d> centre;
    frame_t first_tracked = kInvalidFrameId;
    for (const FrameRow& f : db.ReadFrames()) {
      if (!f.cam_from_world) continue;
      centre[f.frame_id] = f.cam_from_world->Inverse().translation;
      if (f.status == FrameStatus::kTracked && first_tracked == kInvalidFrameId) {
        first_tracked = f.frame_id;
      }
    }
    std::vector<Eigen::Vector3d> src, dst;
    for (const auto& [id, c] : centre) {
      src.push_back(c);
      dst.push_back(gt.at(id).world_from_cam.translation);
    }
    const std::optional<Sim3d> gt_from_est = AlignPointSets(src, dst);
    EXPECT_TRUE(gt_from_est.has_value());
    if (!gt_from_est || first_tracked == kInvalidFrameId) return 0;
    const auto g = [&](frame_t k) { return gt.at(k).world_from_cam.translation; };
    double lap_path = 0;
    for (frame_t k = first_tracked; k < first_tracked + kLapFrames; ++k) {
      lap_path += (g(k + 1) - g(k)).norm();
    }
    std::vector<double> gaps;
    for (frame_t k = first_tracked + 20; k <= first_tracked + 200; ++k) {
      if (!centre.count(k) || !centre.count(k + kLapFrames)) continue;
      const Eigen::Vector3d est =
          gt_from_est->scale * (gt_from_est->rotation * (centre[k + kLapFrames] - centre[k]));
      gaps.push_back((est - (g(k + kLapFrames) - g(k))).norm() / lap_path);
    }
    EXPECT_GT(gaps.size(), 150u);
    if (gaps.empty()) return 0;
    std::nth_element(gaps.begin(), gaps.begin() + gaps.size() / 2, gaps.end());
    return gaps[gaps.size() / 2];
  }
};

TEST_F(LoopClosingTest, ADriftingLoopIsClosedAndTheAteFallsByHalf) {
  const CommandResult synth =
      RunSlamdbTool("slamdb_synth", "--out " + Path("room") + " --loop --frames " +
                                        std::to_string(kFrames) + " --width 360 --height 270");
  ASSERT_EQ(synth.exit_code, 0) << synth.output;

  const std::map<std::string, std::string> open = Run(/*correct_loops=*/false, "open.db");
  ASSERT_FALSE(open.empty());
  // The premise: forward tracking alone drifts by 1% of the path or more by
  // the loop (measured 1.93%), and the loop is seen (detected, not
  // corrected).
  const double open_gap = MedianLoopGap("open.db");
  std::cout << "loop gap without correction: " << 100 * open_gap << "% of a lap\n";
  EXPECT_GE(open_gap, 0.01);
  EXPECT_GE(std::stoi(open.at("loops_detected")), 1);
  EXPECT_EQ(open.at("loops_corrected"), "0");
  EXPECT_EQ(open.at("global_bas"), "0");
  {
    const Database db(Path("open.db"), Database::Mode::kReadOnly);
    const std::string yaml = db.ReadRun()->config_yaml;
    EXPECT_NE(yaml.find("correct_loops: false"), std::string::npos) << yaml;
    EXPECT_NE(yaml.find("global_ba: false"), std::string::npos) << yaml;
  }

  const std::map<std::string, std::string> closed = Run(/*correct_loops=*/true, "closed.db");
  ASSERT_FALSE(closed.empty());
  EXPECT_GE(std::stoi(closed.at("loops_corrected")), 1);
  EXPECT_GE(std::stoi(closed.at("global_bas")), 1);
  EXPECT_EQ(closed.at("maps_at_end"), "1");
  // Measured 2026-12-25: ATE 5.04 cm open, 1.80 cm closed (2.8x); loop gap
  // 1.93% -> 0.32%.
  const double open_ate = std::stod(open.at("ate_global_rmse_m"));
  const double closed_ate = std::stod(closed.at("ate_global_rmse_m"));
  std::cout << "ATE " << open_ate << " m open, " << closed_ate << " m closed\n";
  EXPECT_LE(2 * closed_ate, open_ate);
  const double closed_gap = MedianLoopGap("closed.db");
  std::cout << "loop gap with correction: " << 100 * closed_gap << "% of a lap\n";
  EXPECT_LT(closed_gap, 0.5 * open_gap);
  // Tracking is not worse for it.
  EXPECT_GE(std::stod(closed.at("online_tcr")), std::stod(open.at("online_tcr")));
}

}  // namespace
}  // namespace slamdb
