// slamdb_export_colmap end to end (issue 5): slamdb_run on the shipped sample
// data/synth_room, the export, and the real COLMAP 3.8 on it: its own
// database schema, model_analyzer, model_converter (poses and keypoints read
// back by COLMAP equal the database's) and mapper (reconstructing from
// slamdb's own matches). The COLMAP parts skip when colmap is not installed.
// Plus the tool's user errors on a small hand-made database.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "db/colmap_database.h"
#include "db/database.h"
#include "db/db_test_util.h"
#include "export/colmap_model.h"
#include "temp_dir_test.h"
#include "test_util.h"
#include "util/output_path.h"
#include "test_paths.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string kSample = std::string(SLAMDB_SOURCE_DIR) + "/data/synth_room";
const std::string kColmap = SLAMDB_COLMAP;
const std::string kSqlite3 = SLAMDB_SQLITE3_CLI;

bool HaveColmap() { return !kColmap.empty() && ::access(kColmap.c_str(), X_OK) == 0; }

CommandResult RunTool(const std::string& name, const std::string& args) {
  return RunCommand(std::string(SLAMDB_TOOLS_DIR) + "/" + name + " " + args + " 2>&1");
}

// COLMAP prints its log to stderr; keep it for failures only.
CommandResult RunColmap(const std::string& args) {
  return RunCommand(kColmap + " " + args + " 2>&1");
}

class ExportColmapTest : public TempDirTest {
 protected:
  ExportColmapTest() : TempDirTest("slamdb_export_colmap_test_") {}

  // Names in the test folder, to see that failures leave nothing behind.
  std::vector<std::string> Entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename());
    std::sort(names.begin(), names.end());
    return names;
  }

  // A small run: map 0 with frames 0-3 (tracked, frame 2 lost), features and
  // frame matches, no map points.
  std::string MakeSmallRun() const {
    const std::string path = Path("small.db");
    Database db(path, Database::Mode::kCreate);
    test::WriteSmallRunHeader(&db);
    for (frame_t f = 0; f < 4; ++f) {
      db.WriteFrame(
          test::MakeFrameRecord(f, f == 2 ? FrameStatus::kLost : FrameStatus::kTracked, 40, 0));
    }
    db.FinishWriting();
    return path;
  }

};

// The largest number of registered images among the models in `dir`.
int LargestModel(const std::string& dir, std::string* which) {
  int best = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    const int n = static_cast<int>(ReadColmapModel(e.path().string()).images.size());
    if (n > best) {
      best = n;
      *which = e.path().string();
    }
  }
  return best;
}

TEST_F(ExportColmapTest, SampleRunRoundTripsThroughColmap) {
  const auto start = std::chrono::steady_clock::now();
  const auto seconds = [&start] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  const std::string db_path = Path("run.db");
  CommandResult r =
      RunTool("slamdb_run", "--dataset " + kSample + " --db " + db_path + " --sequential");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string out = Path("colmap");
  r = RunTool("slamdb_export_colmap", "--db " + db_path + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::cout << r.output;
  EXPECT_THAT(r.output, HasSubstr("sparse/0       map 0: "));

  const Database db(db_path, Database::Mode::kReadOnly);
  const std::vector<FrameRow> frames = db.ReadFrames();
  std::map<uint32_t, FrameRow> frame_of_image;
  int posed = 0;
  for (const FrameRow& f : frames) {
    frame_of_image[static_cast<uint32_t>(f.frame_id + 1)] = f;
    posed += f.cam_from_world.has_value();
  }
  ASSERT_GT(posed, 100);

  // database.db: every frame, its keypoints as detected + 0.5.
  {
    const ColmapDatabase colmap(out + "/database.db", ColmapDatabase::Mode::kReadOnly);
    const std::vector<ColmapImageRow> images = colmap.ReadImages();
    ASSERT_EQ(images.size(), frames.size());
    for (const ColmapImageRow& image : images) {
      const FrameRow& f = frame_of_image.at(image.image_id);
      EXPECT_EQ(image.name, f.image_path);
      const FrameRecord record = *db.ReadFrameRecord(f.frame_id);
      const std::vector<ColmapKeypoint> keypoints = colmap.ReadKeypoints(image.image_id);
      ASSERT_EQ(keypoints.size(), record.keypoints.size());
      for (size_t i = 0; i < keypoints.size(); ++i) {
        ASSERT_EQ(keypoints[i].x, static_cast<float>(double{record.keypoints[i].raw_u} + 0.5));
        ASSERT_EQ(keypoints[i].y, static_cast<float>(double{record.keypoints[i].raw_v} + 0.5));
      }
    }
    EXPECT_GT(colmap.ReadTwoViewGeometries().size(), frames.size());
  }
  // Our text and binary files hold one model.
  const ColmapModel binary = ReadColmapModelBinary(out + "/sparse/0");
  const ColmapModel text = ReadColmapModelText(out + "/sparse/0");
  EXPECT_EQ(binary.Validate(), "");
  ASSERT_EQ(binary.images.size(), text.images.size());
  EXPECT_EQ(binary.points3d.size(), text.points3d.size());
  EXPECT_EQ(binary.NumObservations(), text.NumObservations());
  std::cout << "export: " << seconds() << " s\n";

  if (!HaveColmap()) GTEST_SKIP() << "colmap is not installed; COLMAP checks skipped";

  // COLMAP reads the model.
  r = RunColmap("model_analyzer --path " + out + "/sparse/0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("Registered images: " + std::to_string(binary.images.size())));
  EXPECT_THAT(r.output, HasSubstr("Points: " + std::to_string(binary.points3d.size())));

  // Poses and keypoints as COLMAP writes them back equal the database's.
  const std::string converted = Path("converted");
  fs::create_directories(converted);
  r = RunColmap("model_converter --input_path " + out + "/sparse/0 --output_path " + converted +
                " --output_type TXT");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const ColmapModel back = ReadColmapModelText(converted);
  ASSERT_EQ(back.images.size(), binary.images.size());
  for (const ColmapImage& image : back.images) {
    const FrameRow& f = frame_of_image.at(image.image_id);
    ASSERT_TRUE(f.cam_from_world.has_value());
    const Eigen::Quaterniond& q = f.cam_from_world->rotation;
    EXPECT_LT((image.qvec - Eigen::Vector4d(q.w(), q.x(), q.y(), q.z())).cwiseAbs().maxCoeff(),
              1e-9)
        << image.name;
    EXPECT_LT((image.tvec - f.cam_from_world->translation).cwiseAbs().maxCoeff(), 1e-9)
        << image.name;
    const FrameRecord record = *db.ReadFrameRecord(f.frame_id);
    ASSERT_EQ(image.points2d.size(), record.keypoints.size());
    for (size_t i = 0; i < image.points2d.size(); ++i) {
      ASSERT_EQ(image.points2d[i].xy, Eigen::Vector2d(double{record.keypoints[i].raw_u} + 0.5,
                                                      double{record.keypoints[i].raw_v} + 0.5));
    }
  }
  ASSERT_EQ(back.points3d.size(), binary.points3d.size());
  for (size_t i = 0; i < back.points3d.size(); ++i) {
    EXPECT_EQ(back.points3d[i].xyz, binary.points3d[i].xyz);
    EXPECT_EQ(back.points3d[i].track.size(), binary.points3d[i].track.size());
  }
  std::cout << "COLMAP model checks: " << seconds() << " s\n";

  // COLMAP's mapper reconstructs from slamdb's features and matches alone,
  // the camera held fixed (calibrated).
  const std::string mapped = Path("mapped");
  fs::create_directories(mapped);
  r = RunColmap("mapper --database_path " + out + "/database.db --image_path " + kSample +
                " --output_path " + mapped +
                " --Mapper.ba_refine_focal_length 0 --Mapper.ba_refine_principal_point 0"
                " --Mapper.ba_refine_extra_params 0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::string model_dir;
  const int registered = LargestModel(mapped, &model_dir);
  std::cout << "colmap mapper registered " << registered << " of " << frames.size()
            << " frames from slamdb's matches; " << seconds() << " s in all\n";
  RecordProperty("colmap_registered", registered);
  EXPECT_GE(registered, static_cast<int>(0.9 * static_cast<double>(frames.size())));
  EXPECT_EQ(ReadColmapModel(model_dir).Validate(), "");
}

TEST_F(ExportColmapTest, DatabaseSchemaIsColmapsOwn) {
  if (!HaveColmap()) GTEST_SKIP() << "colmap is not installed";
  if (::access(kSqlite3.c_str(), X_OK) != 0) GTEST_SKIP() << "sqlite3 is not installed";
  const std::string ours = Path("ours");
  CommandResult r = RunTool("slamdb_export_colmap", "--db " + MakeSmallRun() + " --out " + ours);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string theirs = Path("theirs.db");
  r = RunColmap("database_creator --database_path " + theirs);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Every table, column (type, NOT NULL, primary key) and index, and the
  // version stamp.
  const std::string query =
      "\"SELECT m.type, m.name, p.name, p.type, p.\\\"notnull\\\", p.pk FROM sqlite_master m "
      "LEFT JOIN pragma_table_info(m.name) p WHERE m.type IN ('table', 'index') "
      "ORDER BY m.name, p.cid; PRAGMA user_version;\"";
  const CommandResult a = RunCommand(kSqlite3 + " " + ours + "/database.db " + query + " 2>&1");
  const CommandResult b = RunCommand(kSqlite3 + " " + theirs + " " + query + " 2>&1");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  ASSERT_EQ(b.exit_code, 0) << b.output;
  EXPECT_THAT(b.output, HasSubstr("two_view_geometries|tvec|BLOB"));
  EXPECT_EQ(a.output, b.output);
}

TEST_F(ExportColmapTest, ToolErrorsAreOneLineAndLeaveNothing) {
  const std::string db = MakeSmallRun();
  const std::string out = Path("out");
  const std::string program = "slamdb_export_colmap: error: ";

  CommandResult r = RunTool("slamdb_export_colmap", "--db " + db + " --out " + out + " --map 9");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output, program + db + ": no map 9 (its maps: 0)\n");
  EXPECT_THAT(Entries(), ::testing::ElementsAre("small.db"));  // No output, no temporary.

  r = RunTool("slamdb_export_colmap", "--db " + db + " --out " + out + " --map 0 --all-maps");
  EXPECT_EQ(r.exit_code, 2);
  r = RunTool("slamdb_export_colmap", "--db " + Path("missing.db") + " --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output, program + Path("missing.db") + ": no such file\n");

  // An empty folder is fine (COLMAP users make one first), with a slash too.
  fs::create_directories(out);
  r = RunTool("slamdb_export_colmap", "--db " + db + " --out " + out + "/ --map 0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(out + "/database.db"));
  EXPECT_TRUE(fs::exists(out + "/sparse/0/images.bin"));
  EXPECT_TRUE(fs::exists(out + "/sparse/0/points3D.txt"));
  EXPECT_THAT(Entries(), ::testing::ElementsAre("out", "small.db"));
  const ColmapModel model = ReadColmapModelBinary(out + "/sparse/0");
  EXPECT_EQ(model.images.size(), 3u);  // Frames 0, 1, 3.
  EXPECT_TRUE(model.points3d.empty());

  // A non-empty one is refused and left as it was, unless --overwrite.
  const auto before = fs::last_write_time(out + "/database.db");
  r = RunTool("slamdb_export_colmap", "--db " + db + " --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output, program + out +
                          ": exists and is not empty (refusing to overwrite; pass --overwrite)\n");
  EXPECT_EQ(fs::last_write_time(out + "/database.db"), before);
  r = RunTool("slamdb_export_colmap", "--db " + db + " --out " + out + " --overwrite");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(Entries(), ::testing::ElementsAre("out", "small.db"));
}

}  // namespace
}  // namespace slamdb
