// Map merging end to end: slamdb_synth renders a room circled by an
// outward-looking camera (exact ground truth), slamdb_compose cuts a jump
// into it (frames 0-250, then 500-999: the camera reappears on the far side,
// where the first map never looked), so relocalization fails and a second
// map begins; when the camera comes round to where the first map began, the
// second map is recognized in it and merged. slamdb_run --sequential twice,
// with and without merging: one map at the end, every frame in it, the
// merge in the database, and the ATE under one Sim(3) over the whole run far
// below the run whose maps stay apart. Then a third run killed in the middle
// of writing the merge, and resumed: the database as before that commit,
// and the resumed run merges the two maps again.
#include <gtest/gtest.h>

#include <csignal>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <string>

#include "db/database.h"
#include "summary_json.h"
#include "temp_dir_test.h"
#include "test_paths.h"
#include "test_util.h"
#include "util/output_path.h"

namespace slamdb {
namespace {

class MapMergeTest : public TempDirTest {
 protected:
  MapMergeTest() : TempDirTest("slamdb_map_merge_test_") {}

  // Renders the room (56 s here) and cuts the jump into it.
  void MakeJump() {
    const CommandResult synth = RunSlamdbTool(
        "slamdb_synth", "--out " + Path("room") + " --loop --frames 1000 --width 480 --height 360");
    ASSERT_EQ(synth.exit_code, 0) << synth.output;
    const CommandResult compose = RunSlamdbTool(
        "slamdb_compose", "--in " + Path("room") + " --out " + Path("jump") +
                              " --ranges 0:250,500:999");
    ASSERT_EQ(compose.exit_code, 0) << compose.output;
  }

  // slamdb_run --sequential on the jump, merging or not; its summary.
  std::map<std::string, std::string> Run(bool merge_maps) {
    const std::string config = Path("config.yaml");
    std::ofstream(config) << "mapping:\n  merge_maps: " << (merge_maps ? "true" : "false")
                          << "\n";
    const std::string seq = Path("jump");
    const CommandResult r = RunSlamdbTool(
        "slamdb_run", "--dataset " + seq + " --db " + Path("run.db") + " --gt " + seq +
                          "/groundtruth.txt --sequential --overwrite --config " + config +
                          " --summary-json " + Path("s.json"));
    EXPECT_EQ(r.exit_code, 0) << r.output;
    std::cout << r.output;
    return ReadSummaryJson(Path("s.json"));
  }
};

TEST_F(MapMergeTest, TheSecondMapIsMergedIntoTheFirstWhenTheCameraComesBack) {
  MakeJump();
  std::map<std::string, std::string> apart = Run(/*merge_maps=*/false);
  ASSERT_FALSE(apart.empty());
  // The premise: the jump forces a second map, and apart they do not fit one
  // frame.
  EXPECT_EQ(apart.at("maps_at_end"), "2");
  const double apart_ate = std::stod(apart.at("ate_global_rmse_m"));

  std::map<std::string, std::string> merged = Run(/*merge_maps=*/true);
  ASSERT_FALSE(merged.empty());
  EXPECT_EQ(merged.at("maps"), "2");
  EXPECT_EQ(merged.at("merges"), "1");
  EXPECT_EQ(merged.at("maps_at_end"), "1");
  const double merged_ate = std::stod(merged.at("ate_global_rmse_m"));
  // Measured: 0.528 m apart, 0.047 m merged (0.127 m while the frames after
  // the jump were tracked from the predicted pose on chance matches, before
  // TrackerOptions::predicted_pose_min_visible_share).
  EXPECT_LT(merged_ate, 0.2 * apart_ate) << apart_ate;
  // Measured 0.891 both ways: the second map is initialized at frame 413 and
  // the recovery worker stops 30 frames short of the jump. (With
  // tracking.reinit_after_frames 30 it was made at 299 and every frame was
  // recovered; 1 is the default for the KITTI occlusion, where it starts
  // the new map on the first clean frame.)
  EXPECT_GE(std::stod(merged.at("overall_tcr")), 0.85);
  EXPECT_EQ(merged.at("overall_tcr"), apart.at("overall_tcr"));

  // The database: every posed frame in the surviving map, the merge's row
  // and event, the view of the maps left.
  const Database db(Path("run.db"), Database::Mode::kReadOnly);
  const std::vector<MapMergeRecord> merges = db.ReadMapMerges();
  ASSERT_EQ(merges.size(), 1u);
  EXPECT_EQ(merges[0].from_map_id, 1);
  EXPECT_EQ(merges[0].into_map_id, 0);
  EXPECT_GE(merges[0].num_inliers, 40);
  EXPECT_GT(merges[0].into_from_from.scale, 0);
  const CommandResult sql = RunCommand(
      "sqlite3 " + Path("run.db") +
      " \"SELECT count(*) FROM maps_at_end; SELECT count(DISTINCT map_id) FROM frames"
      " WHERE qw IS NOT NULL; SELECT count(*) FROM events WHERE type = 'merge';"
      " SELECT count(*) FROM map_points WHERE map_id = 1;"
      " SELECT count(*) FROM (SELECT frame_id, keypoint_idx FROM observations"
      " GROUP BY frame_id, keypoint_idx HAVING count(*) > 1); PRAGMA integrity_check;\"");
  // The last count: no keypoint observes two points (the points made one by
  // the merge are culled in the database too).
  EXPECT_EQ(sql.output, "1\n1\n1\n0\n0\nok\n");

  // Killed in the middle of writing the merge (SLAMDB_TEST_CRASH_AT: the
  // frames moved, the points not yet, in the writer's transaction): the
  // file holds the state before that commit, both maps whole, and no
  // merge. Resumed, both maps are in the atlas again (the resumed run
  // relocalizes in the second and merges it into the first once more).
  const std::string seq = Path("jump");
  const CommandResult killed = RunCommand(
      "SLAMDB_TEST_CRASH_AT=merge " + std::string(SLAMDB_TOOLS_DIR) +
      "/slamdb_run --dataset " + seq + " --db " + Path("killed.db") +
      " --sequential 2>&1");
  EXPECT_TRUE(killed.exit_code == 128 + SIGKILL || killed.exit_code == -1)
      << killed.exit_code << killed.output;
  {
    const Database k(Path("killed.db"), Database::Mode::kReadOnly);
    EXPECT_EQ(k.IntegrityCheck(), "ok");
    EXPECT_TRUE(k.ReadRun()->finished_at.empty());
    EXPECT_TRUE(k.ReadMapMerges().empty());
    const std::vector<MapAtEnd> maps = k.ReadMapsAtEnd();
    ASSERT_EQ(maps.size(), 2u);
    EXPECT_GT(maps[1].keyframes, 0);
    const CommandResult moved = RunCommand(
        "sqlite3 " + Path("killed.db") +
        " \"SELECT count(*) FROM frames WHERE map_id = 1 AND frame_id < 412;"
        " SELECT count(*) FROM map_points WHERE map_id = 1\"");
    // Nothing of map 1 half-moved: the recovered frames before its
    // initialization at 412 are all in map 1 still, and so are its points.
    EXPECT_NE(moved.output.substr(0, moved.output.find('\n')), "0") << moved.output;
    EXPECT_NE(moved.output.substr(moved.output.find('\n') + 1), "0\n") << moved.output;
  }
  const CommandResult resumed = RunSlamdbTool(
      "slamdb_run", "--resume " + Path("killed.db") + " --sequential --summary-json " +
                        Path("resumed.json"));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  std::cout << resumed.output;
  const std::map<std::string, std::string> again = ReadSummaryJson(Path("resumed.json"));
  EXPECT_EQ(again.at("merges"), "1");
  EXPECT_EQ(again.at("maps_at_end"), "1");
  const Database r(Path("killed.db"), Database::Mode::kReadOnly);
  bool resumed_in_both = false;
  for (const EventRecord& e : r.ReadEvents()) {
    if (e.type == EventType::kResume) {
      resumed_in_both = e.detail.find("in map 1 (and in map 0)") != std::string::npos;
    }
  }
  EXPECT_TRUE(resumed_in_both);
  EXPECT_EQ(r.IntegrityCheck(), "ok");
  // The ATE under one Sim(3) (a resumed run takes no --gt): within the
  // bound of the uninterrupted merged run (measured 2026-12-25 with the
  // merge's Sim(3) refined by projection: 0.022 m, merged at frame 495 on 80
  // inliers; uninterrupted 0.052 m, merged at 480 on 42).
  const CommandResult eval = RunSlamdbTool(
      "slamdb_eval", "--db " + Path("killed.db") + " --gt " + seq + "/groundtruth.txt --json");
  ASSERT_EQ(eval.exit_code, 0) << eval.output;
  const double resumed_ate = JsonNumber(eval.output, "ate_global_rmse_m");
  std::cout << "ATE resumed after a kill mid-merge: " << resumed_ate << " m\n";
  EXPECT_LT(resumed_ate, 0.2 * apart_ate) << eval.output;
}

}  // namespace
}  // namespace slamdb
