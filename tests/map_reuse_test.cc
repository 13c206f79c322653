// slamdb_run --map: a new sequence localized in the map of an earlier run's
// database (ORB-SLAM3's map save and load, done by the database). On a real
// sequence when SLAMDB_SHARED_DATA_DIR has it (skipped otherwise), a resumed
// --map run, and the inputs slamdb_run refuses, on the shipped sample.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "app/estimate_io.h"
#include "db/database.h"
#include "eval/trajectory_eval.h"
#include "util/output_path.h"

#include "temp_dir_test.h"
#include "test_util.h"
#include "test_paths.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;

const std::string kSample = std::string(SLAMDB_SOURCE_DIR) + "/data/synth_room";
const std::string kTools = SLAMDB_TOOLS_DIR;

CommandResult Tool(const std::string& name, const std::string& args) {
  return RunCommand(kTools + "/" + name + " " + args + " 2>&1");
}

class MapReuseTest : public TempDirTest {
 protected:
  MapReuseTest() : TempDirTest("slamdb_map_reuse_test_") {}

  // A dataset folder holding frames [first, first + count) of `seq`'s
  // rgb.txt, with its images (linked) and camera file.
  std::string Stretch(const std::string& seq, int first, int count) {
    const std::string out = Path("stretch");
    fs::create_directories(out);
    fs::create_directory_symlink(fs::absolute(seq + "/images"), out + "/images");
    fs::copy_file(seq + "/camera.yaml", out + "/camera.yaml");
    std::ifstream in(seq + "/rgb.txt");
    std::ofstream rgb(out + "/rgb.txt");
    std::string line;
    int index = 0;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      if (index >= first && index < first + count) rgb << line << "\n";
      ++index;
    }
    return out;
  }

};

std::string FileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

// The first 250 frames of vamr_desk make the map; frames 250-449, a new
// sequence that starts where the first ended, are localized in it. Their
// poses must land in the first run's world: one Sim(3) for both runs'
// frames fits the ground truth as well as a single run of the whole does
// (2.0 cm for all of vamr_desk).
TEST_F(MapReuseTest, LocalizesALaterStretchInTheMapOfAnEarlierRun) {
  const std::string seq = std::string(SLAMDB_SHARED_DATA_DIR) + "/vamr_desk";
  if (!fs::exists(seq)) GTEST_SKIP() << seq << " is absent";
  const std::string gt = seq + "/groundtruth.txt";
  CommandResult r = Tool("slamdb_run", "--dataset " + seq + " --db " + Path("base.db") +
                                           " --sequential --max-frames 250");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string base_bytes = FileBytes(Path("base.db"));
  const std::string late = Stretch(seq, 250, 200);
  r = Tool("slamdb_run", "--dataset " + late + " --map " + Path("base.db") + " --db " +
                             Path("late.db") + " --sequential --gt " + gt);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::cout << r.output;
  EXPECT_EQ(FileBytes(Path("base.db")), base_bytes) << "the base database was changed";

  const Database db(Path("late.db"), Database::Mode::kReadOnly);
  EXPECT_EQ(db.IntegrityCheck(), "ok");
  EXPECT_EQ(db.run_id(), 2);
  const std::vector<FrameRow> rows = db.ReadFrames();
  ASSERT_EQ(rows.size(), 200u);
  EXPECT_EQ(db.ReadFramesOfAllRuns().size(), 450u);
  EXPECT_EQ(db.FirstFrameId(), 250);
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].frame_id, static_cast<frame_t>(250 + i));
    EXPECT_EQ(rows[i].run_id, 2);
    if (rows[i].cam_from_world) {
      EXPECT_EQ(rows[i].map_id, 0) << rows[i].frame_id;
    }
  }
  // The views show the new run.
  EXPECT_EQ(db.ReadCompleteness().frames, 200);

  // The map was loaded and relocalized in at once; no map was initialized.
  const std::vector<EventRecord> events = db.ReadEvents();
  ASSERT_GE(events.size(), 2u);
  EXPECT_EQ(events[0].type, EventType::kMapLoaded);
  EXPECT_EQ(events[0].map_id, 0);
  EXPECT_EQ(events[1].type, EventType::kRelocalization);
  EXPECT_LT(events[1].frame_id, 255);
  for (const EventRecord& e : events) {
    EXPECT_NE(e.type, EventType::kInit);
    EXPECT_NE(e.type, EventType::kReinit);
  }
  const Completeness c = db.ReadCompleteness();
  ASSERT_TRUE(c.online_tcr.has_value());
  EXPECT_GE(*c.online_tcr, 0.95);

  // Both runs in one world.
  const Estimate both = EstimateFromFrameRows(db.ReadFramesOfAllRuns(), db.path());
  const TrajectoryEval joint =
      EvaluateTrajectory(both.poses, ReadGroundTruth(gt), TrajectoryEvalOptions());
  ASSERT_EQ(joint.maps.size(), 1u);
  ASSERT_TRUE(joint.ate.has_value());
  std::cout << "ATE of both runs under one Sim(3): " << joint.ate->rmse << " m over "
            << joint.matched << " frames\n";
  EXPECT_EQ(joint.matched, 450u);
  EXPECT_LE(joint.ate->rmse, 0.025);

  // COLMAP export: the base run's images get their run's folder.
  r = Tool("slamdb_export_colmap", "--db " + Path("late.db") + " --out " + Path("colmap"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string images = FileBytes(Path("colmap/sparse/0/images.txt"));
  EXPECT_NE(images.find(" run1/images/img_0001.jpg\n"), std::string::npos);
  EXPECT_NE(images.find(" images/img_0300.jpg\n"), std::string::npos);
}

// A --map run stopped part way goes on with --resume in the same run, the
// same map and with frame ids after the base run's.
TEST_F(MapReuseTest, AStoppedMapRunResumes) {
  CommandResult r = Tool("slamdb_run", "--dataset " + kSample + " --db " + Path("base.db") +
                                           " --sequential --max-frames 80");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string again = Stretch(kSample, 40, 60);
  r = Tool("slamdb_run", "--dataset " + again + " --map " + Path("base.db") + " --db " +
                             Path("late.db") + " --sequential --max-frames 25");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // A stop: the run did not mark itself finished.
  r = RunCommand("sqlite3 " + Path("late.db") +
                 " 'UPDATE runs SET finished_at = NULL WHERE run_id = 2' 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = Tool("slamdb_run", "--resume " + Path("late.db") + " --sequential");
  ASSERT_EQ(r.exit_code, 0) << r.output;

  const Database db(Path("late.db"), Database::Mode::kReadOnly);
  EXPECT_EQ(db.run_id(), 2);
  ASSERT_TRUE(db.ReadRun().has_value());
  EXPECT_FALSE(db.ReadRun()->finished_at.empty());
  const std::vector<FrameRow> rows = db.ReadFrames();
  ASSERT_EQ(rows.size(), 60u);
  int tracked = 0;
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].frame_id, static_cast<frame_t>(80 + i));
    if (rows[i].status == FrameStatus::kTracked) {
      ++tracked;
      EXPECT_EQ(rows[i].map_id, 0) << rows[i].frame_id;
    }
  }
  EXPECT_GE(tracked, 55);
  std::vector<EventType> types;
  for (const EventRecord& e : db.ReadEvents()) types.push_back(e.type);
  ASSERT_GE(types.size(), 3u);
  EXPECT_EQ(types[0], EventType::kMapLoaded);
  EXPECT_NE(std::find(types.begin(), types.end(), EventType::kResume), types.end());
}

// Every input --map cannot use ends with one line naming the file, a
// non-zero exit and no output database.
TEST_F(MapReuseTest, RefusesWhatItCannotLocalizeIn) {
  CommandResult r = Tool("slamdb_run", "--dataset " + kSample + " --db " + Path("base.db") +
                                           " --sequential --max-frames 60");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  fs::copy_file(Path("base.db"), Path("unfinished.db"));
  r = RunCommand("sqlite3 " + Path("unfinished.db") +
                 " 'UPDATE runs SET finished_at = NULL' 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  {
    std::ofstream camera(Path("other_camera.yaml"));
    std::ifstream in(kSample + "/camera.yaml");
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind("fx:", 0) == 0) line = "fx: 301.5";
      camera << line << "\n";
    }
  }
  {
    std::ofstream config(Path("levels.yaml"));
    config << "features:\n  num_levels: 6\n";
  }
  struct Case {
    std::string args;
    std::string message;
  };
  const std::string base = " --map " + Path("base.db");
  const std::vector<Case> cases = {
      {" --map " + Path("missing.db"), Path("missing.db") + ": no such file"},
      {" --map " + Path("unfinished.db"), Path("unfinished.db") + ": its run has not finished"},
      {base + " --map-id 9", Path("base.db") + ": holds no map 9"},
      {base + " --camera " + Path("other_camera.yaml"), Path("base.db") + ": its camera"},
      {base + " --config " + Path("levels.yaml"), Path("base.db") + ": its map has 8 pyramid levels"},
      {" --map-id 0", "--map-id requires --map"},
  };
  for (const Case& c : cases) {
    r = Tool("slamdb_run", "--dataset " + kSample + " --db " + Path("out.db") + c.args);
    EXPECT_NE(r.exit_code, 0) << c.args;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    EXPECT_FALSE(fs::exists(Path("out.db"))) << c.args;
  }
  // The base is never the output, and --resume takes no --map.
  r = Tool("slamdb_run", "--dataset " + kSample + " --db " + Path("base.db") + base +
                             " --overwrite");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--map and --db name the same file"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(Path("base.db")));
  r = Tool("slamdb_run", "--resume " + Path("unfinished.db") + base);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--resume excludes --map"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace slamdb
