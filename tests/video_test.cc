// Video input end to end (issue 19): a video made from a real sequence with
// OpenCV's writer runs as its images do; a video without a camera file gets
// a guessed, self-calibrated camera, a report and a COLMAP export with its
// frames written out as images; slamdb_perturb and slamdb_compose take a
// video too. Skipped when ../shared/data is absent.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <string>

#include "db/database.h"
#include "io/video.h"
#include "temp_dir_test.h"
#include "test_paths.h"
#include "test_util.h"
#include "util/output_path.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;

const std::string kShared = SLAMDB_SHARED_DATA_DIR;

class VideoTest : public TempDirTest {
 protected:
  VideoTest() : TempDirTest("slamdb_video_test_") {}

  // The first `count` frames of `seq` (its rgb.txt) as an MPEG-4 video at
  // `fps` in `path`.
  static void WriteVideo(const std::string& seq, int count, double fps, const std::string& path) {
    std::ifstream in(seq + "/rgb.txt");
    std::string line;
    cv::VideoWriter writer;
    for (int i = 0; i < count && std::getline(in, line);) {
      if (line.empty() || line[0] == '#') continue;
      const cv::Mat image = cv::imread(seq + "/" + line.substr(line.find(' ') + 1));
      ASSERT_FALSE(image.empty()) << line;
      if (!writer.isOpened()) {
        ASSERT_TRUE(writer.open(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('m', 'p', '4', 'v'),
                                fps, image.size(), true));
      }
      writer.write(image);
      ++i;
    }
  }

  // A dataset folder with the first `count` frames of `seq`'s rgb.txt, its
  // images linked and its camera file.
  std::string Prefix(const std::string& seq, int count) const {
    const std::string out = Path("images");
    fs::create_directories(out);
    fs::create_directory_symlink(seq + "/images", out + "/images");
    fs::copy_file(seq + "/camera.yaml", out + "/camera.yaml");
    std::ifstream in(seq + "/rgb.txt");
    std::ofstream rgb(out + "/rgb.txt");
    std::string line;
    for (int i = 0; i < count && std::getline(in, line);) {
      if (line.empty() || line[0] == '#') continue;
      rgb << line << "\n";
      ++i;
    }
    return out;
  }
};

TEST_F(VideoTest, AVideoOfARealSequenceTracksAsItsImagesDo) {
  const std::string seq = kShared + "/vamr_desk";
  if (!IsDirectory(seq)) GTEST_SKIP() << seq << " not present";
  constexpr int kFrames = 150;
  fs::create_directories(Path("video"));
  const std::string video = Path("video/clip.mp4");
  WriteVideo(seq, kFrames, 30, video);
  fs::copy_file(seq + "/camera.yaml", Path("video/camera.yaml"));
  const std::string gt = " --gt " + seq + "/groundtruth.txt --sequential --summary-json ";
  const CommandResult v = RunSlamdbTool(
      "slamdb_run", "--dataset " + video + " --db " + Path("v.db") + gt + Path("v.json"));
  ASSERT_EQ(v.exit_code, 0) << v.output;
  const CommandResult i =
      RunSlamdbTool("slamdb_run", "--dataset " + Prefix(seq, kFrames) + " --db " + Path("i.db") +
                                      gt + Path("i.json"));
  ASSERT_EQ(i.exit_code, 0) << i.output;
  const std::string vj = ReadTextFile(Path("v.json")), ij = ReadTextFile(Path("i.json"));
  // Measured (2026-12-22): online TCR 75.3% from the video, 74.7% from the
  // images; ATE 1.4 and 1.1 mm.
  EXPECT_EQ(JsonNumber(vj, "frames"), kFrames);
  EXPECT_GE(JsonNumber(vj, "online_tcr"), JsonNumber(ij, "online_tcr") - 0.03) << v.output;
  EXPECT_LE(JsonNumber(vj, "ate_rmse_m"), 1.5 * JsonNumber(ij, "ate_rmse_m") + 0.0005)
      << v.output << i.output;

  // The database names the video and its frames, so --resume and the
  // export find them.
  const Database db(Path("v.db"), Database::Mode::kReadOnly);
  EXPECT_EQ(db.ReadRun()->dataset_path, fs::path(video).lexically_normal().string());
  const auto frames = db.ReadFrames();
  ASSERT_EQ(frames.size(), static_cast<size_t>(kFrames));
  EXPECT_EQ(frames[7].image_path, "clip.mp4#7");
  EXPECT_NEAR(frames[30].timestamp - frames[0].timestamp, 1.0, 1e-6);
}

TEST_F(VideoTest, AVideoWithoutCalibrationGetsARunAReportAndAColmapExport) {
  const std::string seq = kShared + "/kitti00_200";
  if (!IsDirectory(seq)) GTEST_SKIP() << seq << " not present";
  constexpr int kFrames = 100;
  const std::string video = Path("drive.mp4");
  WriteVideo(seq, kFrames, 10, video);
  const CommandResult run = RunSlamdbTool(
      "slamdb_run", "--dataset " + video + " --db " + Path("drive.db") + " --gt " + seq +
                        "/groundtruth.txt --sequential --summary-json " + Path("s.json"));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("no camera file; starting from a guessed pinhole"), std::string::npos)
      << run.output;
  const std::string json = ReadTextFile(Path("s.json"));
  EXPECT_NE(json.find("\"camera_origin\": \"guessed, self-calibrated\""), std::string::npos)
      << json;
  // KITTI's fx is 718.856. Measured (2026-12-22): 744 guessed, 704 refined
  // (-2.0%); online TCR 100%, ATE 0.24 m (0.31 m on all 200 frames, where
  // the dataset's own camera gives 1.05 m).
  EXPECT_NEAR(JsonNumber(json, "camera_fx"), 718.856, 0.05 * 718.856) << run.output;
  EXPECT_GE(JsonNumber(json, "online_tcr"), 0.99) << run.output;
  EXPECT_LE(JsonNumber(json, "ate_rmse_m"), 0.4) << run.output;

  const CommandResult report =
      RunSlamdbTool("slamdb_report", "--db " + Path("drive.db") + " --out " + Path("drive.html"));
  ASSERT_EQ(report.exit_code, 0) << report.output;
  EXPECT_GT(fs::file_size(Path("drive.html")), 10000u);

  const CommandResult exported = RunSlamdbTool(
      "slamdb_export_colmap", "--db " + Path("drive.db") + " --out " + Path("colmap"));
  ASSERT_EQ(exported.exit_code, 0) << exported.output;
  EXPECT_NE(exported.output.find("100 video frames written to " + Path("colmap") + "/images"),
            std::string::npos)
      << exported.output;
  EXPECT_NE(exported.output.find("--image_path " + Path("colmap") + "/images"), std::string::npos)
      << exported.output;
  int images = 0;
  for (const auto& e : fs::directory_iterator(Path("colmap/images"))) {
    (void)e;
    ++images;
  }
  EXPECT_EQ(images, kFrames);
  // Named as the database's frames, PNG inside.
  const cv::Mat frame = cv::imread(Path("colmap/images/drive.mp4#42"), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(frame.empty());
  EXPECT_EQ(frame.type(), CV_8UC1);
  EXPECT_EQ(frame.rows, 376);
}

// slamdb_perturb and slamdb_compose on a video: the output is an image
// folder whose untouched frames are the video's decoded frames.
TEST_F(VideoTest, PerturbAndComposeTakeAVideo) {
  const std::string seq = kShared + "/vamr_desk";
  if (!IsDirectory(seq)) GTEST_SKIP() << seq << " not present";
  fs::create_directories(Path("video"));
  const std::string video = Path("video/clip.mp4");
  WriteVideo(seq, 40, 30, video);
  fs::copy_file(seq + "/camera.yaml", Path("video/camera.yaml"));
  FrameReader reader;
  const auto decoded = [&](int index) {
    cv::Mat grey;
    std::string error;
    EXPECT_TRUE(reader.Read(VideoFramePath(video, index), &grey, &error)) << error;
    return grey;
  };
  const auto same = [](const cv::Mat& a, const cv::Mat& b) {
    return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a != b) == 0;
  };
  const auto image_of = [](const std::string& dir, int line_index) {
    std::ifstream in(dir + "/rgb.txt");
    std::string line;
    for (int i = 0; std::getline(in, line);) {
      if (line.empty() || line[0] == '#') continue;
      if (i++ == line_index) {
        return cv::imread(dir + "/" + line.substr(line.find(' ') + 1), cv::IMREAD_GRAYSCALE);
      }
    }
    return cv::Mat();
  };
  const auto frames_of = [](const std::string& dir) {
    std::ifstream in(dir + "/rgb.txt");
    std::string line;
    int n = 0;
    while (std::getline(in, line)) n += !line.empty() && line[0] != '#';
    return n;
  };

  const CommandResult p = RunSlamdbTool(
      "slamdb_perturb", "--in " + video + " --out " + Path("p") +
                            " --spec blur:10:5 --spec rotation:20:5");
  ASSERT_EQ(p.exit_code, 0) << p.output;
  EXPECT_EQ(frames_of(Path("p")), 45);  // Rotation inserts 5 frames.
  EXPECT_TRUE(same(image_of(Path("p"), 0), decoded(0)));
  EXPECT_TRUE(same(image_of(Path("p"), 30), decoded(25)));  // After the 5 inserted.
  EXPECT_FALSE(same(image_of(Path("p"), 12), decoded(12)));  // Blurred.
  EXPECT_TRUE(fs::exists(Path("p/perturbations.json")));

  const CommandResult c = RunSlamdbTool(
      "slamdb_compose", "--in " + video + " --out " + Path("c") + " --ranges 0:19,19:0");
  ASSERT_EQ(c.exit_code, 0) << c.output;
  EXPECT_EQ(frames_of(Path("c")), 40);
  EXPECT_TRUE(same(image_of(Path("c"), 25), decoded(14)));  // 19 - (25 - 20).
  EXPECT_TRUE(same(image_of(Path("c"), 3), decoded(3)));
}

}  // namespace
}  // namespace slamdb
