// slamdb_run end to end: the built tool on the shipped synthetic sample and on
// the real sequences of SLAMDB_SHARED_DATA_DIR (skipped when absent), with the
// acceptance figures of the forward-SLAM issue, plus the user errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <string>

#include "db/database.h"
#include "util/output_path.h"
#include "summary_json.h"
#include "util/yaml.h"

#include "temp_dir_test.h"
#include "test_util.h"
#include "test_paths.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;

CommandResult RunSlamdbRunTool(const std::string& args) {
  return RunCommand(std::string(SLAMDB_TOOLS_DIR) + "/slamdb_run " + args + " 2>&1");
}

class RunToolTest : public TempDirTest {
 protected:
  RunToolTest() : TempDirTest("slamdb_run_test_") {}

  // The --summary-json object (ReadSummaryJson).
  std::map<std::string, std::string> Summary(const std::string& path) const {
    return ReadSummaryJson(path);
  }

  // Runs the sequence folder `seq` in sequential mode against its ground
  // truth into Path("run.db"); the summary.
  std::map<std::string, std::string> RunSequential(const std::string& seq) {
    const CommandResult r = RunSlamdbRunTool("--dataset " + seq + " --db " + Path("run.db") +
                                      " --gt " + seq + "/groundtruth.txt --sequential" +
                                      " --summary-json " + Path("s.json"));
    EXPECT_EQ(r.exit_code, 0) << r.output;
    std::cout << r.output;  // The summary, for the test log.
    return Summary(Path("s.json"));
  }

  // RunSequential on the sequence of SLAMDB_SHARED_DATA_DIR; nothing when
  // the sequence is absent.
  std::map<std::string, std::string> RunSharedSequence(const std::string& name) {
    const std::string seq = std::string(SLAMDB_SHARED_DATA_DIR) + "/" + name;
    if (!fs::exists(seq)) return {};
    return RunSequential(seq);
  }

  // slamdb_eval --json of the last RunSharedSequence's database, with
  // `flags` (e.g. --only-frames).
  YamlNode EvalSharedRun(const std::string& name, const std::string& flags) const {
    const std::string seq = std::string(SLAMDB_SHARED_DATA_DIR) + "/" + name;
    const CommandResult r =
        RunCommand(std::string(SLAMDB_TOOLS_DIR) + "/slamdb_eval --db " + Path("run.db") +
                   " --gt " + seq + "/groundtruth.txt --json " + flags + " 2>&1");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return ParseYaml(r.output, "slamdb_eval --json");
  }

  // The shipped sample with 30 frames of pure rotation before it (Path("rot"))
  // and a config turning recovery keyframes on (Path("kf.yaml")).
  bool MakeRotatedSampleAndKeyframeConfig() const {
    const std::string perturb = std::string(SLAMDB_TOOLS_DIR) + "/slamdb_perturb ";
    const CommandResult r = RunCommand(perturb + "--in " + std::string(SLAMDB_SOURCE_DIR) +
                                       "/data/synth_room --out " + Path("rot") +
                                       " --spec rotation:0:30:10 2>&1");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    std::ofstream(Path("kf.yaml")) << "recovery:\n  insert_keyframes: true\n";
    return r.exit_code == 0;
  }

};

const std::string kSample = std::string(SLAMDB_SOURCE_DIR) + "/data/synth_room";
const std::string kShared = SLAMDB_SHARED_DATA_DIR;

TEST_F(RunToolTest, SyntheticSampleIsTrackedAccuratelyAndEveryFrameHasARow) {
  const CommandResult r = RunSlamdbRunTool("--dataset " + kSample + " --db " + Path("run.db") +
                       " --gt " + kSample + "/groundtruth.txt --sequential" +
                       " --trajectory " + Path("traj.txt") + " --summary-json " +
                       Path("summary.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto s = Summary(Path("summary.json"));
  EXPECT_EQ(s.at("frames"), "150");
  EXPECT_GE(std::stod(s.at("online_tcr")), 0.95) << r.output;
  EXPECT_LT(std::stod(s.at("ate_rmse_m")), 0.02) << r.output;  // Room of 6 x 7 m.
  EXPECT_GE(std::stoi(s.at("keyframes")), 5);
  const Database db(Path("run.db"), Database::Mode::kReadOnly);
  const std::vector<FrameRow> rows = db.ReadFrames();
  ASSERT_EQ(rows.size(), 150u);
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].frame_id, static_cast<frame_t>(i));
    EXPECT_GT(rows[i].num_keypoints, 0);
  }
  EXPECT_EQ(db.IntegrityCheck(), "ok");
  // Memory and disk (issue 18): the database's bytes are the file's (no -wal
  // is left), the peak RSS holds at least the vocabulary and the images.
  EXPECT_EQ(std::stoll(s.at("db_bytes")), static_cast<long long>(fs::file_size(Path("run.db"))));
  EXPECT_NEAR(std::stod(s.at("db_bytes_per_frame")), std::stod(s.at("db_bytes")) / 150, 1e-6);
  if (fs::exists("/proc/self/status")) {
    EXPECT_GT(std::stoll(s.at("peak_rss_bytes")), 10LL << 20) << r.output;
    EXPECT_LT(std::stoll(s.at("peak_rss_bytes")), 4LL << 30) << r.output;
  }
  if (fs::exists("/proc/self/io")) {
    // Counted when pages are dirtied: every page of the file was written at
    // least once, unless the folder is on tmpfs (nothing counted).
    const long long written = std::stoll(s.at("write_bytes"));
    if (written > 0) {
      EXPECT_GE(written, std::stoll(s.at("db_bytes"))) << r.output;
      EXPECT_NEAR(std::stod(s.at("write_amplification")),
                  static_cast<double>(written) / std::stod(s.at("db_bytes")), 1e-6);
    }
  }
  EXPECT_NE(r.output.find("memory/disk    peak RSS "), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(Path("traj.txt")));
  EXPECT_TRUE(fs::exists(Path("traj_keyframes.txt")));
  // Nothing else: no temporary name, no -wal / -shm left by the run.
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"run.db", "summary.json", "traj.txt",
                                             "traj_keyframes.txt"}));
}

TEST_F(RunToolTest, SequentialModeIsDeterministic) {
  for (const char* name : {"a.db", "b.db"}) {
    const CommandResult r = RunSlamdbRunTool("--dataset " + kSample + " --db " + Path(name) +
                         " --sequential --max-frames 60");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  const Database a(Path("a.db"), Database::Mode::kReadOnly);
  const Database b(Path("b.db"), Database::Mode::kReadOnly);
  const auto fa = a.ReadFrames(), fb = b.ReadFrames();
  ASSERT_EQ(fa.size(), fb.size());
  for (size_t i = 0; i < fa.size(); ++i) {
    EXPECT_EQ(fa[i].status, fb[i].status) << i;
    EXPECT_EQ(fa[i].is_keyframe, fb[i].is_keyframe) << i;
    ASSERT_EQ(fa[i].cam_from_world.has_value(), fb[i].cam_from_world.has_value()) << i;
    if (fa[i].cam_from_world) {
      EXPECT_EQ(fa[i].cam_from_world->translation, fb[i].cam_from_world->translation) << i;
      EXPECT_EQ(fa[i].cam_from_world->rotation.coeffs(),
                fb[i].cam_from_world->rotation.coeffs()) << i;
    }
  }
  const auto pa = a.ReadMapPoints(), pb = b.ReadMapPoints();
  ASSERT_EQ(pa.size(), pb.size());
  for (size_t i = 0; i < pa.size(); ++i) {
    EXPECT_EQ(pa[i].point_id, pb[i].point_id);
    EXPECT_EQ(pa[i].position, pb[i].position);
  }
  EXPECT_EQ(a.ReadObservations().size(), b.ReadObservations().size());
}

// The recovery worker on the synthetic sample: the frames before the
// initialization come back from their rows, with their matches and times
// and between recovery_start and recovery_end events, and forward tracking
// is exactly what it is without recovery.
TEST_F(RunToolTest, RecoveryBringsBackTheFramesBeforeInitialization) {
  for (const char* name : {"with", "without"}) {
    const std::string flags = std::string(name) == "with" ? "" : " --no-recovery";
    const CommandResult r = RunSlamdbRunTool(
        "--dataset " + kSample + " --db " + Path(std::string(name) + ".db") + " --gt " +
        kSample + "/groundtruth.txt --sequential --summary-json " +
        Path(std::string(name) + ".json") + flags);
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  const auto with = Summary(Path("with.json"));
  const auto without = Summary(Path("without.json"));
  EXPECT_EQ(with.at("online_tcr"), without.at("online_tcr"));
  EXPECT_EQ(without.at("recovered"), "0");
  EXPECT_EQ(with.at("recovered"), without.at("lost"));
  EXPECT_GT(std::stoi(with.at("recovered")), 0);
  EXPECT_EQ(std::stod(with.at("overall_tcr")), 1.0);

  const Database a(Path("with.db"), Database::Mode::kReadOnly);
  const Database b(Path("without.db"), Database::Mode::kReadOnly);
  const auto fa = a.ReadFrames(), fb = b.ReadFrames();
  ASSERT_EQ(fa.size(), fb.size());
  int recovered = 0;
  for (size_t i = 0; i < fa.size(); ++i) {
    if (fb[i].status == FrameStatus::kTracked) {
      ASSERT_EQ(fa[i].status, FrameStatus::kTracked) << i;
      EXPECT_EQ(fa[i].cam_from_world->translation, fb[i].cam_from_world->translation) << i;
      EXPECT_EQ(fa[i].cam_from_world->rotation.coeffs(),
                fb[i].cam_from_world->rotation.coeffs()) << i;
      continue;
    }
    ASSERT_EQ(fa[i].status, FrameStatus::kRecovered) << i;
    ++recovered;
    EXPECT_TRUE(fa[i].cam_from_world.has_value()) << i;
    ASSERT_TRUE(fa[i].recover_ms.has_value()) << i;
    EXPECT_GT(*fa[i].recover_ms, 0) << i;
    const std::optional<FrameRecord> rec = a.ReadFrameRecord(fa[i].frame_id);
    ASSERT_TRUE(rec.has_value());
    EXPECT_GE(rec->point_matches.size(), 30u) << i;
    EXPECT_EQ(fa[i].num_matched_points, static_cast<int>(rec->point_matches.size())) << i;
    EXPECT_EQ(fa[i].lost_reason, fb[i].reason) << "the tracker's reason is kept";
    const auto m = std::find_if(rec->frame_matches.begin(), rec->frame_matches.end(),
                                [](const FrameMatches& fm) { return fm.kind == "recovery"; });
    ASSERT_NE(m, rec->frame_matches.end()) << i;
    EXPECT_GT(m->other_frame_id, fa[i].frame_id) << "registered in reverse order";
    EXPECT_FALSE(m->pairs.empty()) << i;
  }
  EXPECT_EQ(recovered, std::stoi(with.at("recovered")));
  std::vector<EventType> types;
  for (const EventRecord& e : a.ReadEvents()) types.push_back(e.type);
  const auto start = std::find(types.begin(), types.end(), EventType::kRecoveryStart);
  ASSERT_NE(start, types.end());
  EXPECT_NE(std::find(start, types.end(), EventType::kRecoveryEnd), types.end());
  for (const EventRecord& e : b.ReadEvents()) {
    EXPECT_NE(e.type, EventType::kRecoveryStart);
  }
  EXPECT_EQ(a.IntegrityCheck(), "ok");
}

// recovery.insert_keyframes: pure rotation before the start (slamdb_perturb)
// gives novel frames before the initialization; they come back, some as
// keyframes from recovery whose points have origin recovery.
TEST_F(RunToolTest, NovelRecoveredFramesBecomeKeyframesWhenAsked) {
  ASSERT_TRUE(MakeRotatedSampleAndKeyframeConfig());
  const CommandResult r = RunSlamdbRunTool(
      "--dataset " + Path("rot") + " --db " + Path("run.db") + " --gt " + Path("rot") +
      "/groundtruth.txt --sequential --config " + Path("kf.yaml") + " --summary-json " +
      Path("s.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto s = Summary(Path("s.json"));
  EXPECT_GE(std::stoi(s.at("recovery_keyframes")), 1) << r.output;
  // A keyframe's time is its registration and its local mapping.
  EXPECT_GT(std::stod(s.at("mean_recover_keyframe_ms")), 0) << r.output;
  EXPECT_GE(std::stod(s.at("max_recover_keyframe_ms")),
            std::stod(s.at("mean_recover_keyframe_ms"))) << r.output;
  EXPECT_GE(std::stod(s.at("overall_tcr")), 0.99) << r.output;
  EXPECT_LT(std::stod(s.at("ate_recovered_rmse_m")), 0.02) << r.output;
  const Database db(Path("run.db"), Database::Mode::kReadOnly);
  int recovery_points = 0;
  for (const MapPointRecord& p : db.ReadMapPoints()) {
    recovery_points += p.origin == PointOrigin::kRecovery;
  }
  EXPECT_GT(recovery_points, 0);
  int recovered_keyframes = 0;
  for (const FrameRow& row : db.ReadFrames()) {
    recovered_keyframes += row.status == FrameStatus::kRecovered && row.is_keyframe;
  }
  EXPECT_GE(recovered_keyframes, 1);
  EXPECT_EQ(db.IntegrityCheck(), "ok");
}

// Threaded mode under both recovery policies, with recovery keyframes (so
// the bounded policy's allowance is used): the frames before the
// initialization come back either way; a bad policy is a usage error.
TEST_F(RunToolTest, RecoveryPoliciesInThreadedMode) {
  ASSERT_TRUE(MakeRotatedSampleAndKeyframeConfig());
  for (const char* policy : {"unlimited", "1"}) {
    const std::string db = Path(std::string("p") + policy + ".db");
    const CommandResult r =
        RunSlamdbRunTool("--dataset " + Path("rot") + " --db " + db + " --config " +
                         Path("kf.yaml") + " --recovery-policy " + policy);
    ASSERT_EQ(r.exit_code, 0) << policy << "\n" << r.output;
    const Database d(db, Database::Mode::kReadOnly);
    const Completeness c = d.ReadCompleteness();
    EXPECT_GT(c.recovered, 0) << policy;
    EXPECT_GE(*c.overall_tcr, 0.95) << policy << "\n" << r.output;
    EXPECT_EQ(d.IntegrityCheck(), "ok");
  }
  const CommandResult bad = RunSlamdbRunTool("--dataset " + kSample + " --db " +
                                             Path("bad.db") + " --recovery-policy 0");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--recovery-policy"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(Path("bad.db")));
}

// slamdb_recover on a run made without recovery: a copy of it in which the
// lost frames before the initialization are recovered from the stored rows
// (no dataset is given, so no image can be read), the input left as it was.
TEST_F(RunToolTest, RecoverToolRecoversAFinishedRunFromItsRows) {
  ASSERT_EQ(RunSlamdbRunTool("--dataset " + kSample + " --db " + Path("in.db") +
                             " --sequential --no-recovery")
                .exit_code,
            0);
  const std::string recover = std::string(SLAMDB_TOOLS_DIR) + "/slamdb_recover ";
  const CommandResult r =
      RunCommand(recover + "--db " + Path("in.db") + " --out " + Path("out.db") + " --gt " +
                 kSample + "/groundtruth.txt --summary-json " + Path("s.json") + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto s = Summary(Path("s.json"));
  const Database in(Path("in.db"), Database::Mode::kReadOnly);
  const Database out(Path("out.db"), Database::Mode::kReadOnly);
  const Completeness before = in.ReadCompleteness();
  EXPECT_GT(before.untracked, 0);
  EXPECT_EQ(before.recovered, 0);  // Unchanged input.
  const Completeness after = out.ReadCompleteness();
  EXPECT_EQ(after.recovered, before.untracked);
  EXPECT_EQ(after.tracked, before.tracked);
  EXPECT_EQ(std::stod(s.at("overall_tcr")), 1.0);
  EXPECT_LT(std::stod(s.at("ate_recovered_rmse_m")), 0.05) << r.output;
  EXPECT_EQ(out.IntegrityCheck(), "ok");
  // A second run refuses to overwrite; a missing input is one line.
  const CommandResult again =
      RunCommand(recover + "--db " + Path("in.db") + " --out " + Path("out.db") + " 2>&1");
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.output.find("out.db"), std::string::npos) << again.output;
  const CommandResult missing =
      RunCommand(recover + "--db " + Path("nope.db") + " --out " + Path("x.db") + " 2>&1");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_EQ(std::count(missing.output.begin(), missing.output.end(), '\n'), 1)
      << missing.output;
  EXPECT_FALSE(fs::exists(Path("x.db")));
}

// slamdb_recover with recovery keyframes: novel recovered frames become
// keyframes through local mapping run by the tool, whose points (origin
// recovery) and map changes are written with them, as slamdb_run does.
TEST_F(RunToolTest, RecoverToolMakesKeyframesWhenAsked) {
  ASSERT_TRUE(MakeRotatedSampleAndKeyframeConfig());
  CommandResult r = RunSlamdbRunTool("--dataset " + Path("rot") + " --db " + Path("in.db") +
                                     " --sequential --no-recovery");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string recover = std::string(SLAMDB_TOOLS_DIR) + "/slamdb_recover ";
  r = RunCommand(recover + "--db " + Path("in.db") + " --out " + Path("out.db") + " --gt " +
                 Path("rot") + "/groundtruth.txt --config " + Path("kf.yaml") +
                 " --summary-json " + Path("s.json") + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto s = Summary(Path("s.json"));
  EXPECT_GE(std::stoi(s.at("recovery_keyframes")), 1) << r.output;
  EXPECT_GE(std::stod(s.at("overall_tcr")), 0.99) << r.output;
  EXPECT_LT(std::stod(s.at("ate_recovered_rmse_m")), 0.02) << r.output;

  const Database in(Path("in.db"), Database::Mode::kReadOnly);
  const Database out(Path("out.db"), Database::Mode::kReadOnly);
  EXPECT_EQ(out.IntegrityCheck(), "ok");
  int recovery_points = 0;
  for (const MapPointRecord& p : out.ReadMapPoints()) {
    recovery_points += p.origin == PointOrigin::kRecovery && !p.culled;
  }
  EXPECT_GT(recovery_points, 0);
  std::map<frame_t, FrameRow> rows;
  int recovered_keyframes = 0;
  for (const FrameRow& row : out.ReadFrames()) {
    rows[row.frame_id] = row;
    recovered_keyframes += row.status == FrameStatus::kRecovered && row.is_keyframe;
  }
  // Keyframe culling may later drop some of them as redundant.
  EXPECT_GE(recovered_keyframes, 1);
  EXPECT_LE(recovered_keyframes, std::stoi(s.at("recovery_keyframes")));
  std::cout << r.output;
  // Every observation is by a keyframe with a pose, of a live point; and the
  // map gained observations.
  std::map<point3d_t, bool> culled;
  for (const MapPointRecord& p : out.ReadMapPoints()) culled[p.point_id] = p.culled;
  const std::vector<Observation> obs = out.ReadObservations();
  for (const Observation& o : obs) {
    ASSERT_TRUE(rows.count(o.frame_id));
    if (!culled.at(o.point_id)) {
      EXPECT_TRUE(rows.at(o.frame_id).is_keyframe) << o.frame_id;
      EXPECT_TRUE(rows.at(o.frame_id).cam_from_world.has_value()) << o.frame_id;
    }
  }
  EXPECT_GT(obs.size(), in.ReadObservations().size());
}

// Forward-SLAM acceptance on the real sequences (issue figures: vamr_desk
// online TCR >= 85% and ATE <= 2.5 cm; kitti00_200 online TCR >= 99%;
// euroc_v101_static initializes no map and reports no_parallax).
TEST_F(RunToolTest, VamrDeskInitializesEarlyAndTracksAccurately) {
  const auto s = RunSharedSequence("vamr_desk");
  if (s.empty()) GTEST_SKIP() << "vamr_desk not present";
  EXPECT_GE(std::stod(s.at("online_tcr")), 0.85);
  EXPECT_LE(std::stod(s.at("ate_rmse_m")), 0.025);
  // Recovery issue: the frames before the initialization come back
  // (overall TCR >= 99%) as accurate as the tracked ones (ATE within 1.5x).
  EXPECT_GE(std::stod(s.at("overall_tcr")), 0.99);
  EXPECT_LE(std::stod(s.at("ate_recovered_rmse_m")),
            1.5 * std::stod(s.at("ate_tracked_rmse_m")));
  // Scale consistency (trajectory issue) where the ground truth holds: it is
  // the camera's pose relative to the checkerboard, and from about frame 390
  // a hand moves the board over the desk. On frames 0-389 (2026-12-21:
  // window-scale max/min 1.03, 1-s displacement error 4.2 mm, ATE 3.0 mm).
  const YamlNode e = EvalSharedRun("vamr_desk", "--only-frames 0:389");
  EXPECT_LE(e.Get("window_scale_ratio").AsDouble(), 1.5);
  EXPECT_LE(e.Get("displacement_rmse_m").AsDouble(), 0.013);
  EXPECT_LE(e.Get("ate_global_rmse_m").AsDouble(), 0.014);
  EXPECT_EQ(e.Get("short_stretch_share").AsDouble(), 0.0);
}

TEST_F(RunToolTest, KittiIsTrackedThroughout) {
  const auto s = RunSharedSequence("kitti00_200");
  if (s.empty()) GTEST_SKIP() << "kitti00_200 not present";
  EXPECT_GE(std::stod(s.at("online_tcr")), 0.99);
  // No scale drift through the turn (2026-12-21: the two 100-frame windows'
  // scales 16.71 and 18.16, max/min 1.09; no 1-s stretch short).
  EXPECT_LE(std::stod(s.at("window_scale_ratio")), 1.2);
  EXPECT_EQ(std::stod(s.at("short_stretch_share")), 0.0);
  EXPECT_EQ(s.at("maps"), "1");
}

// A textured object (a third of the view wide) crossing the view for 30
// frames during the turn, where the new view comes in behind it: the map
// explains 15-30 keypoints of a frame for about 15 frames. Tracked from the
// predicted pose (TrackerOptions::predicted_pose_radius_factor) and with
// those frames as keyframes. Before: lost at frame 127 for good, online TCR
// 85%, two maps. 2026-12-22: every frame tracked, one map, ATE under one
// Sim(3) 1.21 m (the plain sequence 1.05 m).
TEST_F(RunToolTest, KittiWithAMovingObjectIsTrackedThroughout) {
  const std::string seq = kShared + "/kitti00_200";
  if (!fs::exists(seq)) GTEST_SKIP() << "kitti00_200 not present";
  const CommandResult p = RunCommand(std::string(SLAMDB_TOOLS_DIR) +
                                     "/slamdb_perturb --in " + seq + " --out " +
                                     Path("obj") + " --spec object:110:30:0.35 2>&1");
  ASSERT_EQ(p.exit_code, 0) << p.output;
  const auto s = RunSequential(Path("obj"));
  EXPECT_GE(std::stod(s.at("online_tcr")), 0.99);
  EXPECT_EQ(s.at("maps"), "1");
  EXPECT_LE(std::stod(s.at("ate_global_rmse_m")), 1.4);
  EXPECT_LE(std::stod(s.at("window_scale_ratio")), 1.2);
}

// Threaded, frames fed as fast as possible: each frame after a keyframe
// waits for that keyframe's new points (SlamSystemOptions::wait_for_mapping).
// Without the wait the tracker ran ahead of local mapping through the turn
// and lost frames in 6 of 10 runs (online TCR 55-85%, 2-3 maps); with it, 0
// of 38 runs, 10 of them with the machine busy.
TEST_F(RunToolTest, KittiAsFastAsPossibleLosesNoFrameToLocalMapping) {
  const std::string seq = std::string(SLAMDB_SHARED_DATA_DIR) + "/kitti00_200";
  if (!fs::exists(seq)) GTEST_SKIP() << "kitti00_200 not present";
  const CommandResult r = RunSlamdbRunTool("--dataset " + seq + " --db " + Path("run.db") +
                                           " --summary-json " + Path("s.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::cout << r.output;
  const auto s = Summary(Path("s.json"));
  EXPECT_GE(std::stod(s.at("online_tcr")), 0.99);
  EXPECT_EQ(s.at("maps"), "1");
  EXPECT_GT(std::stod(s.at("mapping_wait_s")), 0.0);
  EXPECT_NE(r.output.find("mapping wait "), std::string::npos);
}

// A car moving forward, initialized late (tracking.initialize_from_frame):
// walking back from the first map, each earlier frame sees less of it. With
// walk points (recovery.triangulate_points) the walk goes on to the start;
// without, it ends after a few frames. Forward tracking is the same (without
// recovery keyframes, which would make the two runs' maps differ; with them
// the walk's recovered frames measured 0.31 m).
TEST_F(RunToolTest, WalkPointsCarryRecoveryBackBeforeALateKittiInitialization) {
  const std::string seq = kShared + "/kitti00_200";
  if (!fs::exists(seq)) GTEST_SKIP() << "kitti00_200 not present";
  for (const char* name : {"walk", "nowalk"}) {
    std::ofstream(Path(std::string(name) + ".yaml"))
        << "tracking:\n  initialize_from_frame: 30\nrecovery:\n  insert_keyframes: false\n"
        << "  triangulate_points: " << (std::string(name) == "walk" ? "true" : "false") << "\n";
    const CommandResult r = RunSlamdbRunTool(
        "--dataset " + seq + " --max-frames 60 --sequential --gt " + seq +
        "/groundtruth.txt --config " + Path(std::string(name) + ".yaml") + " --db " +
        Path(std::string(name) + ".db") + " --summary-json " +
        Path(std::string(name) + ".json"));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    std::cout << name << ":\n" << r.output;
  }
  const auto walk = Summary(Path("walk.json"));
  const auto nowalk = Summary(Path("nowalk.json"));
  EXPECT_EQ(walk.at("online_tcr"), "0.5");
  EXPECT_EQ(nowalk.at("online_tcr"), "0.5");
  // Measured: 30 of 30 with walk points, 4 of 30 without.
  EXPECT_GE(std::stoi(walk.at("recovered")), 27);
  EXPECT_GE(std::stoi(walk.at("recovered")), std::stoi(nowalk.at("recovered")) + 15);
  // The walk back covers about 21 m. Measured: ATE of the recovered frames
  // 0.25 m (the tracked ones 0.07 m, same alignment); pairing each frame
  // with its direct neighbour instead gave 0.35 m.
  EXPECT_LE(std::stod(walk.at("ate_recovered_rmse_m")), 0.30);

  const Database a(Path("walk.db"), Database::Mode::kReadOnly);
  const Database b(Path("nowalk.db"), Database::Mode::kReadOnly);
  const auto fa = a.ReadFrames(), fb = b.ReadFrames();
  ASSERT_EQ(fa.size(), 60u);
  ASSERT_EQ(fb.size(), 60u);
  for (size_t i = 0; i < fa.size(); ++i) {
    if (i < 30) {
      EXPECT_EQ(fa[i].lost_reason, FailureReason::kNotInitialized) << i;
      continue;
    }
    ASSERT_EQ(fa[i].status, FrameStatus::kTracked) << i;
    EXPECT_EQ(fa[i].cam_from_world->translation, fb[i].cam_from_world->translation) << i;
  }
  // The recovered frames' stored matches name map points only.
  std::set<point3d_t> point_ids;
  for (const MapPointRecord& p : a.ReadMapPoints()) point_ids.insert(p.point_id);
  for (size_t i = 0; i < 30; ++i) {
    if (fa[i].status != FrameStatus::kRecovered) continue;
    const std::optional<FrameRecord> rec = a.ReadFrameRecord(fa[i].frame_id);
    ASSERT_TRUE(rec.has_value());
    for (const PointMatch& m : rec->point_matches) {
      EXPECT_TRUE(point_ids.count(m.point_id)) << i << " " << m.point_id;
    }
  }
  const auto end = a.ReadEvents();
  bool found = false;
  for (const EventRecord& e : end) {
    if (e.type == EventType::kRecoveryEnd) {
      found = e.detail.find("points triangulated for the walk") != std::string::npos;
    }
  }
  EXPECT_TRUE(found);
  EXPECT_EQ(a.IntegrityCheck(), "ok");
}

TEST_F(RunToolTest, StandingStillInitializesNothing) {
  const std::string seq = kShared + "/euroc_v101_static";
  if (!fs::exists(seq)) GTEST_SKIP() << seq << " not present";
  const CommandResult r = RunSlamdbRunTool("--dataset " + seq + " --db " + Path("run.db") + " --sequential");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Database db(Path("run.db"), Database::Mode::kReadOnly);
  EXPECT_TRUE(db.ReadMaps().empty());
  int no_parallax = 0, frames = 0;
  for (const FrameRow& row : db.ReadFrames()) {
    ++frames;
    EXPECT_FALSE(row.cam_from_world.has_value());
    no_parallax += row.reason == FailureReason::kNoParallax;
  }
  EXPECT_EQ(frames, 95);
  // Every frame after the first (the initializer's reference) lacks parallax.
  EXPECT_EQ(no_parallax, frames - 1);
}

// The progress line and the log levels: quiet in a pipe unless asked; events
// at info, every frame at debug; a wrong level is a usage error.
TEST_F(RunToolTest, ProgressLineAndLogLevels) {
  const std::string base = "--dataset " + kSample + " --sequential --max-frames 40 --db ";
  const CommandResult quiet = RunSlamdbRunTool(base + Path("a.db"));
  ASSERT_EQ(quiet.exit_code, 0) << quiet.output;
  EXPECT_EQ(quiet.output.find("frame 40/40"), std::string::npos) << quiet.output;
  EXPECT_EQ(quiet.output.find(": info: "), std::string::npos) << quiet.output;

  // stderr alone, so the summary on stdout does not mix in.
  const CommandResult progress = RunCommand(std::string(SLAMDB_TOOLS_DIR) +
                                            "/slamdb_run " + base + Path("b.db") +
                                            " --progress --log-level info 2>&1 >/dev/null");
  ASSERT_EQ(progress.exit_code, 0) << progress.output;
  // Not a terminal: plain lines, no control codes; the last one shows every
  // frame done, and the initialization is logged on a line of its own.
  EXPECT_EQ(progress.output.find('\r'), std::string::npos) << progress.output;
  EXPECT_EQ(progress.output.find('\033'), std::string::npos) << progress.output;
  EXPECT_NE(progress.output.find("\nslamdb_run: frame 40/40 "), std::string::npos)
      << progress.output;
  EXPECT_NE(progress.output.find("\nslamdb_run: info: frame "), std::string::npos)
      << progress.output;
  EXPECT_NE(progress.output.find(": init (map 0)"), std::string::npos) << progress.output;
  EXPECT_EQ(progress.output.back(), '\n');
  EXPECT_EQ(progress.output.find(": debug: "), std::string::npos) << progress.output;

  const CommandResult debug =
      RunSlamdbRunTool(base + Path("c.db") + " --log-level debug");
  ASSERT_EQ(debug.exit_code, 0) << debug.output;
  // One line per frame.
  size_t frame_lines = 0;
  for (size_t at = debug.output.find(": debug: frame "); at != std::string::npos;
       at = debug.output.find(": debug: frame ", at + 1)) {
    ++frame_lines;
  }
  EXPECT_EQ(frame_lines, 40u) << debug.output;

  const CommandResult bad = RunSlamdbRunTool(base + Path("d.db") + " --log-level loud");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--log-level"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(Path("d.db")));
}

TEST_F(RunToolTest, UserErrorsAreOneLineAndLeaveNoOutput) {
  auto expect_error = [&](const std::string& args, const std::string& names) {
    const CommandResult r = RunSlamdbRunTool(args);
    EXPECT_EQ(r.exit_code, 1) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(names), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  };
  expect_error("--dataset " + Path("missing") + " --db " + Path("x.db"), Path("missing"));
  std::ofstream(Path("bad.yaml")) << "features:\n  num_features: lots\n";
  expect_error("--dataset " + kSample + " --db " + Path("x.db") + " --config " +
                   Path("bad.yaml"),
               Path("bad.yaml") + ":2");
  std::ofstream(Path("cam.yaml")) << "fx: 0\nfy: 1\ncx: 1\ncy: 1\nwidth: 480\nheight: 360\n";
  expect_error("--dataset " + kSample + " --db " + Path("x.db") + " --camera " +
                   Path("cam.yaml"),
               Path("cam.yaml"));
  std::ofstream(Path("small.yaml")) << "fx: 300\nfy: 300\ncx: 160\ncy: 120\nwidth: 320\nheight: 240\n";
  expect_error("--dataset " + kSample + " --db " + Path("x.db") + " --camera " +
                   Path("small.yaml"),
               "320x240");
  expect_error("--dataset " + kSample + " --db " + Path("nodir") + "/x.db", Path("nodir"));
  // An existing output is refused and left as it was.
  std::ofstream(Path("exists.db")) << "keep me";
  expect_error("--dataset " + kSample + " --db " + Path("exists.db"), "--overwrite");
  EXPECT_EQ(ReadFileToString(Path("exists.db")), "keep me");
  // Nothing else was created by the failed runs.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) files += e.is_regular_file();
  EXPECT_EQ(files, 4);  // bad.yaml, cam.yaml, small.yaml, exists.db.
  EXPECT_FALSE(fs::exists(Path("x.db")));
}

}  // namespace
}  // namespace slamdb
