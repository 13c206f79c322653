// slamdb_colmap_check end to end (issue 5).
//
// With the real COLMAP 3.8 (skipped when colmap or SLAMDB_SHARED_DATA_DIR is
// absent), on the first 50 frames of kitti00_200 (tracked) and the first 80
// of vamr_desk (38 recovered: the map is initialized late): slamdb_run, the
// check (export, `colmap mapper` on slamdb's matches, comparison), COLMAP's
// model read back here and compared again, agreement figures asserted; then
// one agreeing frame's pose (a recovered one on vamr_desk) corrupted in a
// copy of the database and the check run again on COLMAP's same
// reconstruction (--reuse: COLMAP's input, the export, does not depend on
// the pose): that frame is flagged, the others keep their verdicts. About
// 30 s and 45 s on an idle 2-core machine.
//
// With a stand-in colmap script (always run): the tool's report when COLMAP
// returns slamdb's own poses, a corrupted pose flagged, --full-pipeline's
// COLMAP command lines, and the user errors (one line, non-zero exit).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "db/database.h"
#include "db/db_test_util.h"
#include "export/colmap_check.h"
#include "export/colmap_model.h"
#include "temp_dir_test.h"
#include "test_util.h"
#include "util/output_path.h"
#include "test_paths.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const std::string kColmap = SLAMDB_COLMAP;
const std::string kShared = SLAMDB_SHARED_DATA_DIR;
const std::string kError = "slamdb_colmap_check: error: ";

bool HaveColmap() { return !kColmap.empty() && ::access(kColmap.c_str(), X_OK) == 0; }

CommandResult RunTool(const std::string& name, const std::string& args) {
  return RunCommand(std::string(SLAMDB_TOOLS_DIR) + "/" + name + " " + args + " 2>&1");
}

CommandResult RunCheck(const std::string& args) { return RunTool("slamdb_colmap_check", args); }

// The last line of a tool's output (progress lines come before an error).
std::string LastLine(const std::string& output) {
  std::string s = output;
  if (!s.empty() && s.back() == '\n') s.pop_back();
  const size_t nl = s.rfind('\n');
  return (nl == std::string::npos ? s : s.substr(nl + 1)) + "\n";
}

int CountOf(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// Summed distance between consecutive posed frames of map `map_id`.
double TrajectoryLength(const std::vector<FrameRow>& frames, map_t map_id) {
  double length = 0;
  std::optional<Eigen::Vector3d> last;
  for (const FrameRow& f : frames) {
    if (!f.cam_from_world || f.map_id != map_id) continue;
    const Eigen::Vector3d c = f.cam_from_world->Inverse().translation;
    if (last) length += (c - *last).norm();
    last = c;
  }
  return length;
}

// Turns frame `frame_id`'s camera by `degrees` about its x axis and moves it
// by `distance` along the world's y axis, in a copy of `db_path`.
void CorruptPose(const std::string& db_path, const std::string& copy, frame_t frame_id,
                 double degrees, double distance) {
  fs::copy_file(db_path, copy);
  Database db(copy, Database::Mode::kReadWrite);
  const FrameRow f = *db.ReadFrameRow(frame_id);
  Rigid3d world_from_cam = f.cam_from_world->Inverse();
  world_from_cam.rotation =
      world_from_cam.rotation * Eigen::AngleAxisd(degrees * M_PI / 180, Eigen::Vector3d::UnitX());
  world_from_cam.translation += Eigen::Vector3d(0, distance, 0);
  db.UpdateFramePose(frame_id, world_from_cam.Inverse());
  db.FinishWriting();
}

// A prefix of a real sequence: what slamdb_run gets and what COLMAP needs.
struct RealPrefix {
  std::string sequence;
  int frames;
  std::string mapper_options;
  int min_recovered;  // Recovered frames the run must have.
};

class ColmapCheckToolTest : public TempDirTest {
 protected:
  ColmapCheckToolTest() : TempDirTest("slamdb_colmap_check_test_") {}

  // A hand-made run of frames 0-9 in map 0 (0-2 recovered, 6 lost, the
  // others tracked), and a dataset folder with its (empty) image files.
  std::string MakeSmallRun(std::string* dataset) const {
    *dataset = Path("dataset");
    fs::create_directories(*dataset + "/images");
    const std::string path = Path("small.db");
    Database db(path, Database::Mode::kCreate);
    test::WriteSmallRunHeader(&db, *dataset);
    for (frame_t f = 0; f < 10; ++f) {
      const FrameStatus status = f < 3    ? FrameStatus::kRecovered
                                 : f == 6 ? FrameStatus::kLost
                                          : FrameStatus::kTracked;
      const FrameRecord record = test::MakeFrameRecord(f, status, 40, 0);
      db.WriteFrame(record);
      std::ofstream(*dataset + "/" + record.image_path) << "";
    }
    db.FinishWriting();
    return path;
  }

  // An executable shell script standing in for colmap.
  std::string FakeColmap(const std::string& body) const {
    const std::string path = Path("colmap");
    std::ofstream(path) << "#!/bin/sh\n" << body;
    ::chmod(path.c_str(), 0755);
    return path;
  }

  // A stand-in whose mapper "reconstructs" slamdb's own exported model.
  std::string FakeColmapReturningSlamdbModel(const std::string& work) const {
    return FakeColmap(
        "cmd=$1; out=''\n"
        "while [ $# -gt 0 ]; do [ \"$1\" = --output_path ] && out=$2; shift; done\n"
        "echo \"stand-in colmap $cmd\"\n"
        "if [ \"$cmd\" = mapper ]; then mkdir -p \"$out/0\" && cp " +
        work + "/export/sparse/0/*.bin \"$out/0/\"; fi\n");
  }

  // slamdb_run on the prefix, the check and its figures; then a corrupted
  // pose. Skips nothing: the caller checks that the data and colmap exist.
  void CheckRealPrefix(const RealPrefix& prefix);

};

TEST_F(ColmapCheckToolTest, OwnPosesAgreeAndACorruptedOneIsFlagged) {
  std::string dataset;
  const std::string db = MakeSmallRun(&dataset);
  const std::string work = Path("work");
  const std::string colmap = FakeColmapReturningSlamdbModel(work);
  CommandResult r = RunCheck("--db " + db + " --work " + work + " --colmap " + colmap);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::cout << r.output;
  EXPECT_THAT(r.output, HasSubstr("  mapped/0     9 images; map 0: 9 posed by both, aligned on 9"));
  EXPECT_THAT(r.output, HasSubstr("both 9 (tracked 6, recovered 3), only slamdb 0"));
  EXPECT_THAT(r.output, HasSubstr("9 agree, 0 disagree; recovered 3: 3 agree, 0 disagree, 0 not "
                                  "registered by COLMAP, 0 not aligned"));
  EXPECT_THAT(r.output, HasSubstr("images         " + dataset + "\n"));  // The run's folder.
  EXPECT_TRUE(fs::exists(work + "/check.json"));
  EXPECT_THAT(ReadFileToString(work + "/colmap.log"), HasSubstr("stand-in colmap mapper"));

  // Frame 1 (recovered) turned by 10 degrees: flagged, on COLMAP's same
  // reconstruction (--reuse), the others still agree.
  const std::string corrupted = Path("corrupted.db");
  CorruptPose(db, corrupted, 1, 10, 0);
  r = RunCheck("--db " + corrupted + " --work " + work + " --colmap " + colmap + " --reuse --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output, ReadFileToString(work + "/check.json"));
  EXPECT_THAT(r.output, HasSubstr("\"frame_id\": 1,\n          \"image\": \"images/1.png\",\n"
                                  "          \"status\": \"recovered\""));
  EXPECT_EQ(CountOf(r.output, "\"verdict\": \"disagrees\""), 1);
  EXPECT_EQ(CountOf(r.output, "\"verdict\": \"agrees\""), 8);
  EXPECT_EQ(CountOf(r.output, "\"verdict\": \"not_posed\""), 1);
  EXPECT_THAT(r.output, HasSubstr("\"colmap_s\": null"));  // Reused.
  EXPECT_THAT(r.output, HasSubstr("\"disagrees\": 1,"));
  const std::vector<FrameRow> frames = Database(corrupted, Database::Mode::kReadOnly).ReadFrames();
  const ColmapCheckResult check = CompareWithColmap(
      frames, {{"mapped/0", ReadColmapModel(work + "/mapped/0")}}, ColmapCheckOptions());
  EXPECT_EQ(check.frames[1].verdict, ColmapVerdict::kDisagrees);
  EXPECT_NEAR(*check.frames[1].rotation_deg, 10, 1e-6);
  // The table names it.
  r = RunCheck("--db " + corrupted + " --work " + work + " --colmap " + colmap + " --reuse");
  EXPECT_THAT(r.output, HasSubstr("recovered 3: 2 agree, 1 disagree"));
  EXPECT_THAT(r.output, ::testing::ContainsRegex("\n +1  recovered +0  mapped/0 +10.000 .* disagrees\n"));
}

TEST_F(ColmapCheckToolTest, FullPipelineRunsColmapWithTheCalibration) {
  std::string dataset;
  const std::string db = MakeSmallRun(&dataset);
  const std::string work = Path("work");
  const std::string colmap = FakeColmapReturningSlamdbModel(work);
  const CommandResult r = RunCheck("--db " + db + " --work " + work + " --images " + dataset +
                                   " --colmap " + colmap + " --full-pipeline" +
                                   " --mapper-option Mapper.init_max_forward_motion=1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("COLMAP's own pipeline"));
  EXPECT_THAT(r.output, HasSubstr("  full/sparse/0 9 images"));
  // The verdict rests on COLMAP's own features when they ran.
  EXPECT_THAT(r.output, HasSubstr("\nrests on       colmap_full: COLMAP's own SIFT features"));
  EXPECT_THAT(ReadFileToString(work + "/check.json"),
              HasSubstr("\"check_verdict_features\": \"colmap_sift\",\n"));
  const std::string log = ReadFileToString(work + "/colmap.log");
  EXPECT_THAT(log, HasSubstr(" feature_extractor --database_path " + work + "/full"));
  EXPECT_THAT(log, HasSubstr("--image_path " + dataset + " --image_list_path "));
  EXPECT_THAT(log, HasSubstr("--ImageReader.single_camera 1 --ImageReader.camera_model PINHOLE "
                             "--ImageReader.camera_params 500,500,320,240 "
                             "--SiftExtraction.use_gpu 0\n"));
  EXPECT_THAT(log, HasSubstr(" sequential_matcher --database_path "));
  EXPECT_THAT(log, HasSubstr("--SiftMatching.use_gpu 0\n"));
  EXPECT_EQ(CountOf(log, "--Mapper.ba_refine_focal_length 0 --Mapper.ba_refine_principal_point 0 "
                         "--Mapper.ba_refine_extra_params 0 --Mapper.init_max_forward_motion 1\n"),
            2);
  EXPECT_EQ(ReadFileToString(work + "/full/image_list.txt"),
            "images/0.png\nimages/1.png\nimages/2.png\nimages/3.png\nimages/4.png\n"
            "images/5.png\nimages/6.png\nimages/7.png\nimages/8.png\nimages/9.png\n");
}

TEST_F(ColmapCheckToolTest, FramesSelectWhatColmapGetsAndWhatIsCompared) {
  std::string dataset;
  const std::string db = MakeSmallRun(&dataset);
  const std::string work = Path("work");
  const std::string colmap = FakeColmapReturningSlamdbModel(work);
  CommandResult r = RunCheck("--db " + db + " --work " + work + " --colmap " + colmap +
                             " --frames 1:9");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::cout << r.output;
  // Frames 1-9 (6 lost); the stand-in's model holds the 9 posed frames,
  // frame 0 outside the selection.
  EXPECT_EQ(ReadFileToString(work + "/mapped_image_list.txt"),
            "images/1.png\nimages/2.png\nimages/3.png\nimages/4.png\nimages/5.png\n"
            "images/6.png\nimages/7.png\nimages/8.png\nimages/9.png\n");
  EXPECT_THAT(ReadFileToString(work + "/colmap.log"),
              HasSubstr(" --image_list_path " + work + "/mapped_image_list.txt "));
  EXPECT_THAT(r.output, HasSubstr(": 9 of its 10 frames (--frames / --frame-step) (tracked 6, "
                                  "recovered 2, lost 1,"));
  EXPECT_THAT(r.output, HasSubstr("  mapped/0     9 images (1 not slamdb's); map 0: 8 posed"));
  EXPECT_THAT(r.output, HasSubstr("  features     slamdb's own ORB keypoints and matches"));
  EXPECT_THAT(r.output, HasSubstr("\nverdict        inconclusive (window scale not measured"));
  EXPECT_THAT(r.output, HasSubstr("\nrests on       slamdb_matches: slamdb's own ORB"));
  const std::string json = ReadFileToString(work + "/check.json");
  EXPECT_THAT(json, HasSubstr("\"frame_range\": \"1:9\",\n  \"frame_step\": 1,\n"
                              "  \"window_frames\": 50,\n  \"max_scale_ratio\": 1.5,\n"
                              "  \"check_verdict\": \"inconclusive\",\n"
                              "  \"check_verdict_from\": \"slamdb_matches\",\n"
                              "  \"check_verdict_features\": \"slamdb_orb\",\n"));
  EXPECT_THAT(json, HasSubstr("\"features\": \"slamdb_orb\","));
  EXPECT_THAT(json, HasSubstr("\"windows\": [\n"));

  // COLMAP's results for another selection are not reused.
  r = RunCheck("--db " + db + " --work " + work + " --colmap " + colmap +
               " --frames 2:9 --reuse");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(LastLine(r.output), kError + work + "/mapped_image_list.txt: lists other frames "
                                "(made for another --frames / --frame-step? drop --reuse or "
                                "pass --overwrite)\n");
  r = RunCheck("--db " + db + " --work " + work + " --colmap " + colmap + " --frames 20:30");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output, kError + db + ": no frame of the run in --frames 20:30\n");
  EXPECT_EQ(RunCheck("--db " + db + " --work " + work + " --frames 5:3").exit_code, 2);
  EXPECT_EQ(RunCheck("--db " + db + " --work " + work + " --frame-step 0").exit_code, 2);
  EXPECT_EQ(RunCheck("--db " + db + " --work " + work + " --window-frames 2").exit_code, 2);
}

TEST_F(ColmapCheckToolTest, ErrorsAreOneLine) {
  std::string dataset;
  const std::string db = MakeSmallRun(&dataset);
  const std::string work = Path("work");
  const std::string missing = Path("missing.db");
  CommandResult r = RunCheck("--db " + missing + " --work " + work);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output, kError + missing + ": no such file\n");
  r = RunCheck("--db " + db + " --work " + work + " --images " + Path("nowhere"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output, kError + Path("nowhere") + ": no such folder\n");
  r = RunCheck("--db " + db + " --work " + work + " --images " + Path(""));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output, kError + dir_.string() +
                          ": no image images/0.png (frame 0); --images must be the run's "
                          "dataset\n");
  r = RunCheck("--db " + db + " --work " + work + " --colmap " + Path("no_colmap"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output, kError + Path("no_colmap") +
                          ": no such executable (pass --colmap with COLMAP 3.8's binary)\n");
  r = RunCheck("--db " + db + " --work " + work + " --mapper-option Mapper.x");
  EXPECT_EQ(r.exit_code, 2);
  r = RunCheck("--db " + db + " --work " + work + " --reuse --overwrite");
  EXPECT_EQ(r.exit_code, 2);
  r = RunCheck("--db " + db + " --work " + work + " --max-position-rel 0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(work));  // Nothing made before the inputs are checked.

  // COLMAP failing.
  std::string colmap = FakeColmap("echo 'something went wrong'\nexit 3\n");
  r = RunCheck("--db " + db + " --work " + work + " --colmap " + colmap);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(LastLine(r.output),
            kError + "colmap mapper failed (exit code 3); see " + work + "/colmap.log\n");
  EXPECT_THAT(ReadFileToString(work + "/colmap.log"), HasSubstr("something went wrong"));
  EXPECT_TRUE(fs::exists(work + "/export/database.db"));
  EXPECT_FALSE(fs::exists(work + "/mapped"));  // No partial output.

  // A non-empty work folder is refused unless --overwrite or --reuse.
  r = RunCheck("--db " + db + " --work " + work + " --colmap " + colmap);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output, kError + work +
                          ": exists and is not empty (pass --reuse to keep its COLMAP results "
                          "or --overwrite to replace them)\n");

  // COLMAP 3.8 finding no initial pair.
  colmap = FakeColmap("echo 'ERROR: failed to create sparse model'\nexit 1\n");
  r = RunCheck("--db " + db + " --work " + work + " --colmap " + colmap + " --overwrite");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(LastLine(r.output),
            kError + work +
                "/export/database.db: colmap mapper made no model (no good initial image pair; "
                "for forward motion try --mapper-option Mapper.init_max_forward_motion=1); see " +
                work + "/colmap.log\n");

  // COLMAP succeeding without a model.
  colmap = FakeColmap("exit 0\n");
  r = RunCheck("--db " + db + " --work " + work + " --colmap " + colmap + " --reuse");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(LastLine(r.output), kError + work + "/mapped: colmap mapper made no model (see " +
                                    work + "/colmap.log)\n");

  // --reuse refuses another run's export.
  const std::string other = Path("other.db");
  {
    Database o(other, Database::Mode::kCreate);
    o.WriteRun(RunInfo());
    o.WriteCamera(Camera{640, 480, 500, 500, 320, 240});
    o.WriteMap({0, 0, MapReason::kInit});
    o.WriteFrame(test::MakeFrameRecord(0, FrameStatus::kTracked, 40, 0));
    o.FinishWriting();
  }
  r = RunCheck("--db " + other + " --work " + work + " --images " + dataset + " --colmap " +
               colmap + " --reuse");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output, kError + work + "/export/database.db: its images are not the frames of " +
                          other + " (made from another run? drop --reuse or pass --overwrite)\n");
}

void ColmapCheckToolTest::CheckRealPrefix(const RealPrefix& prefix) {
  const std::string seq = kShared + "/" + prefix.sequence;
  const auto start = std::chrono::steady_clock::now();
  const auto seconds = [&start] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };

  const std::string db = Path("run.db");
  CommandResult r = RunTool("slamdb_run", "--dataset " + seq + " --db " + db +
                                              " --sequential --max-frames " +
                                              std::to_string(prefix.frames));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string work = Path("work");
  r = RunCheck("--db " + db + " --work " + work + " --colmap " + kColmap + prefix.mapper_options);
  ASSERT_EQ(r.exit_code, 0) << r.output << ReadFileToString(work + "/colmap.log");
  std::cout << r.output << "slamdb_run and the check: " << seconds() << " s\n";

  // COLMAP's model, read back here, compared again.
  const std::vector<FrameRow> frames = Database(db, Database::Mode::kReadOnly).ReadFrames();
  ASSERT_EQ(frames.size(), static_cast<size_t>(prefix.frames));
  std::vector<NamedColmapModel> models;
  for (const auto& e : fs::directory_iterator(work + "/mapped")) {
    models.push_back({"mapped/" + e.path().filename().string(), ReadColmapModel(e.path())});
  }
  ASSERT_FALSE(models.empty());
  const ColmapCheckResult check = CompareWithColmap(frames, models, ColmapCheckOptions());
  const int posed = check.slamdb.tracked + check.slamdb.recovered;
  ASSERT_GE(posed, prefix.frames * 9 / 10);
  ASSERT_GE(check.slamdb.recovered, prefix.min_recovered);
  EXPECT_GE(check.both.total(), posed * 9 / 10);
  ASSERT_TRUE(check.rotation_deg.has_value());
  EXPECT_LT(check.rotation_deg->median, 0.5);
  EXPECT_LT(check.position_rel->median, 0.01);
  EXPECT_GE(check.agree, check.both.total() * 9 / 10);
  EXPECT_EQ(check.recovered_agree + check.recovered_disagree, check.both.recovered);
  EXPECT_GE(check.recovered_agree, check.both.recovered * 8 / 10);
  RecordProperty("colmap_registered", check.colmap_registered);
  RecordProperty("agree", check.agree);
  // The tool reports the same figures.
  char line[200];
  std::snprintf(line, sizeof(line), "  verdicts     %d agree, %d disagree;", check.agree,
                check.disagree);
  EXPECT_THAT(r.output, HasSubstr(line));
  std::snprintf(line, sizeof(line), "  rotation     median %.3f deg, max %.3f deg (%d frames)",
                check.rotation_deg->median, check.rotation_deg->max, check.rotation_deg->count);
  EXPECT_THAT(r.output, HasSubstr(line));

  // One frame that agreed, in the middle (a recovered one when there are),
  // turned by 5 degrees and moved by 5 % of the trajectory length.
  frame_t victim = kInvalidFrameId;
  std::vector<frame_t> candidates;
  for (const FrameStatus status : {FrameStatus::kRecovered, FrameStatus::kTracked}) {
    for (const FrameComparison& c : check.frames) {
      if (c.status == status && c.verdict == ColmapVerdict::kAgrees) candidates.push_back(c.frame_id);
    }
    if (!candidates.empty()) break;
  }
  ASSERT_FALSE(candidates.empty());
  victim = candidates[candidates.size() / 2];
  const std::string corrupted = Path("corrupted.db");
  CorruptPose(db, corrupted, victim, 5, 0.05 * TrajectoryLength(frames, frames[victim].map_id));
  const std::string work2 = Path("work2");
  fs::copy(work, work2, fs::copy_options::recursive);
  r = RunCheck("--db " + corrupted + " --work " + work2 + " --colmap " + kColmap + " --reuse");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::cout << r.output;
  EXPECT_THAT(r.output, ::testing::ContainsRegex("\n +" + std::to_string(victim) +
                                                 "  [a-z]+ +[0-9]+  mapped/[0-9]+ .* disagrees\n"));
  const std::vector<FrameRow> corrupted_frames =
      Database(corrupted, Database::Mode::kReadOnly).ReadFrames();
  const ColmapCheckResult after = CompareWithColmap(corrupted_frames, models, ColmapCheckOptions());
  EXPECT_EQ(after.frames[victim].verdict, ColmapVerdict::kDisagrees);
  EXPECT_GT(*after.frames[victim].rotation_deg, 4.0);
  EXPECT_GT(*after.frames[victim].position_rel, 0.03);
  for (size_t i = 0; i < after.frames.size(); ++i) {
    if (static_cast<frame_t>(i) == victim) continue;
    EXPECT_EQ(after.frames[i].verdict, check.frames[i].verdict) << "frame " << i;
  }
  std::cout << "in all " << seconds() << " s\n";
}

// A car driving forward (tracked frames only).
TEST_F(ColmapCheckToolTest, KittiPrefixAgreesAndACorruptedPoseIsFlagged) {
  const RealPrefix prefix = {"kitti00_200", 50,
                             " --mapper-option Mapper.init_max_forward_motion=1", 0};
  if (!IsDirectory(kShared + "/" + prefix.sequence)) GTEST_SKIP() << "kitti00_200 not present";
  if (!HaveColmap()) GTEST_SKIP() << "colmap is not installed";
  CheckRealPrefix(prefix);
}

// A hand-held camera whose first 38 frames are recovered (the map is
// initialized late); a recovered frame is corrupted.
TEST_F(ColmapCheckToolTest, VamrPrefixRecoveredFramesAgreeAndACorruptedOneIsFlagged) {
  const RealPrefix prefix = {"vamr_desk", 80, "", 30};
  if (!IsDirectory(kShared + "/" + prefix.sequence)) GTEST_SKIP() << "vamr_desk not present";
  if (!HaveColmap()) GTEST_SKIP() << "colmap is not installed";
  CheckRealPrefix(prefix);
}

}  // namespace
}  // namespace slamdb
