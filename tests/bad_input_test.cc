// The bad-input corpus (tests/bad_inputs, see its README.md) through the real
// tools: one bad frame costs that frame only (a lost row, reason
// unreadable_image); every other bad input ends the tool with one line
// naming the file, a non-zero exit and no output.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "db/database.h"
#include "util/output_path.h"

#include "temp_dir_test.h"
#include "test_util.h"
#include "test_paths.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;

const std::string kSample = std::string(SLAMDB_SOURCE_DIR) + "/data/synth_room";
const std::string kCorpus = std::string(SLAMDB_SOURCE_DIR) + "/tests/bad_inputs";
constexpr int kFrames = 40;

class BadInputTest : public TempDirTest {
 protected:
  BadInputTest() : TempDirTest("slamdb_bad_input_") {}

  // The first kFrames frames of the sample in `name`/, images copied, with
  // frame i's image replaced by the file replacements[i].
  std::string MakeSequence(const std::string& name,
                           const std::map<int, std::string>& replacements = {}) const {
    const fs::path seq = dir_ / name;
    fs::create_directories(seq / "images");
    fs::copy_file(kSample + "/camera.yaml", seq / "camera.yaml");
    std::ifstream in(kSample + "/rgb.txt");
    std::ofstream rgb(seq / "rgb.txt");
    std::ofstream gt(seq / "groundtruth.txt");
    std::string line;
    int i = 0;
    while (std::getline(in, line) && i < kFrames) {
      if (line.empty() || line[0] == '#') continue;
      const std::string image = line.substr(line.find(' ') + 1);
      const auto r = replacements.find(i);
      fs::copy_file(r != replacements.end() ? r->second : kSample + "/" + image, seq / image);
      rgb << line << "\n";
      ++i;
    }
    return seq.string();
  }

  CommandResult Tool(const std::string& name, const std::string& args) const {
    return RunCommand(std::string(SLAMDB_TOOLS_DIR) + "/" + name + " " + args + " 2>&1");
  }

  // One line naming `names`, exit code `code`, nothing new in the folder.
  void ExpectOneLineError(const std::string& tool, const std::string& args,
                          const std::string& names, int code = 1) const {
    std::vector<std::string> before;
    for (const auto& e : fs::recursive_directory_iterator(dir_)) before.push_back(e.path());
    const CommandResult r = Tool(tool, args);
    EXPECT_EQ(r.exit_code, code) << tool << " " << args << "\n" << r.output;
    EXPECT_NE(r.output.find(names), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    std::vector<std::string> after;
    for (const auto& e : fs::recursive_directory_iterator(dir_)) after.push_back(e.path());
    EXPECT_EQ(before.size(), after.size()) << tool << " left output behind:\n" << r.output;
  }

};

TEST_F(BadInputTest, ABadFrameCostsThatFrameOnly) {
  // A colour copy of frame 12 (read as grey, tracked like the others).
  const cv::Mat grey = cv::imread(kSample + "/images/000012.png", cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(grey.empty());
  cv::Mat colour;
  cv::cvtColor(grey, colour, cv::COLOR_GRAY2BGR);
  ASSERT_TRUE(cv::imwrite(Path("colour.png"), colour));
  const std::map<int, std::string> bad = {{20, kCorpus + "/empty.png"},
                                          {22, kCorpus + "/truncated.png"},
                                          {24, kCorpus + "/not_an_image.png"},
                                          {26, kCorpus + "/small_64x48.png"},
                                          {12, Path("colour.png")}};
  const std::string seq = MakeSequence("frames", bad);
  const CommandResult r = Tool("slamdb_run", "--dataset " + seq + " --db " + Path("run.db") +
                                                 " --sequential --no-recovery");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Each bad frame is named on a warning line of its own.
  for (const char* file : {"000020.png", "000022.png", "000024.png", "000026.png"}) {
    EXPECT_NE(r.output.find(std::string(file) + ": "), std::string::npos) << file << "\n" << r.output;
  }
  EXPECT_NE(r.output.find("image is 64x48"), std::string::npos) << r.output;
  const Database db(Path("run.db"), Database::Mode::kReadOnly);
  const std::vector<FrameRow> rows = db.ReadFrames();
  ASSERT_EQ(rows.size(), static_cast<size_t>(kFrames));
  for (const FrameRow& row : rows) {
    if (row.frame_id == 12) {
      EXPECT_NE(row.reason, FailureReason::kUnreadableImage);
      EXPECT_GT(row.num_keypoints, 0);
    } else if (bad.count(static_cast<int>(row.frame_id))) {
      EXPECT_EQ(row.status, FrameStatus::kLost) << row.frame_id;
      EXPECT_EQ(row.reason, FailureReason::kUnreadableImage) << row.frame_id;
      EXPECT_EQ(row.num_keypoints, 0) << row.frame_id;
    }
  }
  // The frames between and after the bad ones are tracked: the run went on.
  int tracked_after = 0;
  for (const FrameRow& row : rows) {
    tracked_after += row.frame_id > 26 && row.status == FrameStatus::kTracked;
  }
  EXPECT_GE(tracked_after, 10) << r.output;
}

TEST_F(BadInputTest, BadListsAndCamerasEndTheRunWithOneLine) {
  for (const char* list : {"rgb_duplicate.txt", "rgb_backwards.txt", "rgb_missing_image.txt",
                           "rgb_bad_line.txt", "rgb_bad_timestamp.txt"}) {
    const std::string seq = MakeSequence(std::string("list_") + list);
    fs::copy_file(kCorpus + "/" + list, seq + "/rgb.txt", fs::copy_options::overwrite_existing);
    // FILE:LINE of the bad entry.
    ExpectOneLineError("slamdb_run", "--dataset " + seq + " --db " + Path("x.db"),
                       seq + "/rgb.txt:");
  }
  const std::string seq = MakeSequence("cameras");
  for (const char* camera : {"camera_nan.yaml", "camera_fx_zero.yaml", "camera_text.yaml",
                             "camera_malformed.yaml", "camera_fisheye_no_k4.yaml"}) {
    ExpectOneLineError("slamdb_run",
                       "--dataset " + seq + " --db " + Path("x.db") + " --camera " + kCorpus +
                           "/" + camera,
                       kCorpus + "/" + camera);
  }
}

TEST_F(BadInputTest, VideosThatDoNotDecodeEndTheRunWithOneLine) {
  ExpectOneLineError("slamdb_run",
                     "--dataset " + kCorpus + "/not_a_video.mp4 --db " + Path("x.db"),
                     kCorpus + "/not_a_video.mp4: not a video FFmpeg can read");
  // The sample's first 30 frames as an MJPEG AVI, cut in half: it opens, but
  // decodes fewer frames than it declares.
  const std::string whole = Path("whole.avi");
  {
    cv::VideoWriter writer(whole, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                           10, cv::Size(480, 360), true);
    ASSERT_TRUE(writer.isOpened());
    std::ifstream in(kSample + "/rgb.txt");
    std::string line;
    for (int i = 0; i < 30 && std::getline(in, line);) {
      if (line.empty() || line[0] == '#') continue;
      const cv::Mat image = cv::imread(kSample + "/" + line.substr(line.find(' ') + 1));
      ASSERT_EQ(image.cols, 480);
      writer.write(image);
      ++i;
    }
  }
  const fs::path cut = dir_ / "cut" / "clip.avi";
  fs::create_directories(cut.parent_path());
  {
    std::ifstream in(whole, std::ios::binary);
    std::string bytes(fs::file_size(whole) / 2, '\0');
    in.read(&bytes[0], static_cast<std::streamsize>(bytes.size()));
    std::ofstream(cut, std::ios::binary) << bytes;
  }
  fs::remove(whole);
  fs::copy_file(kSample + "/camera.yaml", cut.parent_path() / "camera.yaml");
  ExpectOneLineError("slamdb_run", "--dataset " + cut.string() + " --db " + Path("x.db"),
                     cut.string() + ": truncated or corrupt video");
  // A file that is neither a folder nor a video.
  ExpectOneLineError("slamdb_run",
                     "--dataset " + kCorpus + "/rgb_bad_line.txt --db " + Path("x.db"),
                     kCorpus + "/rgb_bad_line.txt: not a folder, nor a video file");
}

TEST_F(BadInputTest, DatabasesOfAnotherKindAreRefused) {
  const std::string foreign = kCorpus + "/not_slamdb.db";
  const std::string seq = MakeSequence("seq");
  // A copy: a tool must not touch the corpus even when it refuses it.
  fs::copy_file(foreign, Path("foreign.db"));
  const std::string db = Path("foreign.db");
  ExpectOneLineError("slamdb_run", "--resume " + db, db + ": not a slamdb database");
  ExpectOneLineError("slamdb_eval", "--db " + db + " --gt " + kSample + "/groundtruth.txt",
                     db + ": not a slamdb database");
  ExpectOneLineError("slamdb_report", "--db " + db + " --out " + Path("r.html"),
                     db + ": not a slamdb database");
  ExpectOneLineError("slamdb_export_colmap", "--db " + db + " --out " + Path("colmap"),
                     db + ": not a slamdb database");
  ExpectOneLineError("slamdb_recover", "--db " + db + " --out " + Path("out.db"),
                     db + ": not a slamdb database");
  // A text file named .db is not a database at all.
  std::ofstream(Path("text.db")) << "hello\n";
  ExpectOneLineError("slamdb_eval", "--db " + Path("text.db") + " --gt " + kSample +
                                        "/groundtruth.txt",
                     Path("text.db"));
}

TEST_F(BadInputTest, UnwritableOutputFolderIsRefused) {
  if (::geteuid() == 0) GTEST_SKIP() << "root writes into read-only folders";
  const std::string seq = MakeSequence("seq");
  fs::create_directories(dir_ / "ro");
  fs::permissions(dir_ / "ro", fs::perms::owner_read | fs::perms::owner_exec);
  ExpectOneLineError("slamdb_run", "--dataset " + seq + " --db " + Path("ro") + "/x.db",
                     Path("ro"));
  fs::permissions(dir_ / "ro", fs::perms::owner_all);
}

}  // namespace
}  // namespace slamdb
