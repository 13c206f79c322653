// Runs the built slamdb_synth and slamdb_perturb: sequences that io reads
// back, determinism, atomic output on errors and Ctrl-C, bad specs, and the
// ground truth of perturbed sequences (synthetic, where a fresh render at the
// written pose is the reference, and the real vamr_desk).
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/wait.h>

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "io/dataset.h"
#include "io/image.h"
#include "io/trajectory.h"
#include "synth/scene.h"
#include "util/output_path.h"
#include "test_paths.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;

// A minimal JSON reader of the test's own (the tool writes with JsonWriter).
struct Json {
  enum Type { kNull, kBool, kNumber, kString, kArray, kObject } type = kNull;
  bool boolean = false;
  double number = 0;
  std::string string;
  std::vector<Json> array;
  std::map<std::string, Json> object;

  const Json& operator[](const std::string& key) const {
    static const Json null;
    auto it = object.find(key);
    return it == object.end() ? null : it->second;
  }
  bool Has(const std::string& key) const { return object.count(key) > 0; }
};

class JsonParser {
 public:
  explicit JsonParser(const std::string& text) : s_(text) {}
  // False on any syntax error or trailing garbage.
  bool Parse(Json* out) {
    if (!Value(out)) return false;
    Space();
    return i_ == s_.size();
  }

 private:
  void Space() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_])))
      ++i_;
  }
  bool Literal(const char* word) {
    const std::string w(word);
    if (s_.compare(i_, w.size(), w) != 0) return false;
    i_ += w.size();
    return true;
  }
  bool String(std::string* out) {
    if (s_[i_] != '"') return false;
    for (++i_; i_ < s_.size(); ++i_) {
      char c = s_[i_];
      if (c == '"') {
        ++i_;
        return true;
      }
      if (c == '\\') {
        if (++i_ >= s_.size()) return false;
        c = s_[i_];
        if (c == 'n') c = '\n';
        if (c == 't') c = '\t';
        if (c == 'u') {
          i_ += 4;
          c = '?';
        }
      }
      *out += c;
    }
    return false;
  }
  bool Value(Json* v) {
    Space();
    if (i_ >= s_.size()) return false;
    const char c = s_[i_];
    if (c == '{') {
      v->type = Json::kObject;
      ++i_;
      Space();
      if (i_ < s_.size() && s_[i_] == '}') return ++i_, true;
      while (true) {
        Space();
        std::string key;
        if (i_ >= s_.size() || !String(&key)) return false;
        Space();
        if (i_ >= s_.size() || s_[i_++] != ':') return false;
        if (!Value(&v->object[key])) return false;
        Space();
        if (i_ >= s_.size()) return false;
        if (s_[i_] == ',') {
          ++i_;
          continue;
        }
        return s_[i_++] == '}';
      }
    }
    if (c == '[') {
      v->type = Json::kArray;
      ++i_;
      Space();
      if (i_ < s_.size() && s_[i_] == ']') return ++i_, true;
      while (true) {
        v->array.emplace_back();
        if (!Value(&v->array.back())) return false;
        Space();
        if (i_ >= s_.size()) return false;
        if (s_[i_] == ',') {
          ++i_;
          continue;
        }
        return s_[i_++] == ']';
      }
    }
    if (c == '"') {
      v->type = Json::kString;
      return String(&v->string);
    }
    if (Literal("true")) return v->type = Json::kBool, v->boolean = true, true;
    if (Literal("false")) return v->type = Json::kBool, true;
    if (Literal("null")) return v->type = Json::kNull, true;
    char* end = nullptr;
    v->number = std::strtod(s_.c_str() + i_, &end);
    if (end == s_.c_str() + i_) return false;
    v->type = Json::kNumber;
    i_ = end - s_.c_str();
    return true;
  }

  const std::string& s_;
  size_t i_ = 0;
};

struct ToolRun {
  int exit_code = -1;
  std::string out, err;
};

std::string ToolPath(const std::string& name) {
  return std::string(SLAMDB_TOOLS_DIR) + "/" + name;
}

std::string Quote(const std::string& s) { return "'" + s + "'"; }

class SynthToolsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string templ =
        (fs::temp_directory_path() / "slamdb_synth_test_XXXXXX").string();
    ASSERT_NE(mkdtemp(templ.data()), nullptr);
    scratch_ = templ;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(scratch_, ec);
  }

  // Runs `prefix tool args` with stdout/stderr captured.
  ToolRun Run(const std::string& tool, const std::string& args,
              const std::string& prefix = "") {
    const std::string out = (scratch_ / "stdout.txt").string();
    const std::string err = (scratch_ / "stderr.txt").string();
    const std::string command = prefix + Quote(ToolPath(tool)) + " " + args +
                                " >" + Quote(out) + " 2>" + Quote(err);
    const int status = std::system(command.c_str());
    ToolRun run;
    run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    run.out = ReadFileToString(out);
    run.err = ReadFileToString(err);
    return run;
  }

  std::string Path(const std::string& name) const {
    return (scratch_ / name).string();
  }

  // Scratch entries named `name` or a temporary sibling of it.
  int EntriesStartingWith(const std::string& name) const {
    int n = 0;
    for (const auto& e : fs::directory_iterator(scratch_)) {
      if (e.path().filename().string().rfind(name, 0) == 0) ++n;
    }
    return n;
  }

  fs::path scratch_;
};

const char kSynthSmall[] = "--frames 20 --width 320 --height 240 --seed 5";

TEST_F(SynthToolsTest, SynthWritesASequenceThatOpenDatasetReadsBack) {
  const ToolRun run =
      Run("slamdb_synth", "--out " + Quote(Path("seq")) +
                              " --frames 12 --width 320 "
                              "--height 240 --distortion --seed 5");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const Dataset dataset = OpenDataset(Path("seq"));
  ASSERT_EQ(dataset.frames.size(), 12u);
  ASSERT_TRUE(dataset.camera.has_value());
  const Camera& camera = dataset.camera->camera;
  EXPECT_EQ(camera.width, 320);
  EXPECT_EQ(camera.height, 240);
  EXPECT_DOUBLE_EQ(camera.k1, -0.25);
  EXPECT_DOUBLE_EQ(camera.k2, 0.06);
  ASSERT_TRUE(dataset.camera->fps.has_value());
  EXPECT_DOUBLE_EQ(*dataset.camera->fps, 30);
  ASSERT_FALSE(dataset.groundtruth_path.empty());
  const std::vector<StampedPose> gt =
      ReadTumTrajectory(dataset.groundtruth_path);
  ASSERT_EQ(gt.size(), 12u);
  for (size_t i = 0; i < gt.size(); ++i) {
    EXPECT_NEAR(gt[i].timestamp, i / 30.0, 1e-6);
    EXPECT_NEAR(dataset.frames[i].timestamp, gt[i].timestamp, 1e-9);
    const Rigid3d expected = RoomCameraPose(dataset.frames[i].timestamp);
    EXPECT_LT((gt[i].world_from_cam.translation - expected.translation).norm(),
              1e-8);
    EXPECT_LT(
        RotationAngleDeg(gt[i].world_from_cam.rotation, expected.rotation),
        1e-6);
    cv::Mat grey;
    std::string error;
    ASSERT_TRUE(ReadGreyImage(dataset.ImagePath(i), &grey, &error)) << error;
    EXPECT_EQ(grey.cols, 320);
    EXPECT_EQ(grey.rows, 240);
  }
  EXPECT_NE(ReadFileToString(Path("seq/README.txt")).find("--seed 5"),
            std::string::npos);

  // Same command, same bytes.
  ASSERT_EQ(Run("slamdb_synth", "--out " + Quote(Path("again")) +
                                    " --frames 12 --width 320 --height 240 "
                                    "--distortion --seed 5")
                .exit_code,
            0);
  for (int i = 0; i < 12; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "/images/%06d.png", i);
    EXPECT_EQ(ReadFileToString(Path("seq") + name),
              ReadFileToString(Path("again") + name))
        << name;
  }
  EXPECT_EQ(ReadFileToString(Path("seq/groundtruth.txt")),
            ReadFileToString(Path("again/groundtruth.txt")));

  // An existing output is refused unless --overwrite.
  const ToolRun refused =
      Run("slamdb_synth", "--out " + Quote(Path("seq")) + " --frames 2");
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find("already exists"), std::string::npos)
      << refused.err;
  EXPECT_EQ(OpenDataset(Path("seq")).frames.size(), 12u);
  ASSERT_EQ(Run("slamdb_synth",
                "--out " + Quote(Path("seq")) + " --frames 2 --overwrite")
                .exit_code,
            0);
  EXPECT_EQ(OpenDataset(Path("seq")).frames.size(), 2u);
  EXPECT_EQ(EntriesStartingWith("seq"), 1);
}

// Ctrl-C while rendering: SIGINT once the temporary output folder exists
// (so the handler is installed), then neither it nor the final folder stays.
TEST_F(SynthToolsTest, SynthInterruptedLeavesNoOutput) {
  const std::string big = Path("big");
  const std::string script =
      Quote(ToolPath("slamdb_synth")) + " --out " + Quote(big) +
      " --frames 5000 --width 320 --height 240 2>" + Quote(Path("err.txt")) +
      " & pid=$!; for i in $(seq 600); do ls -d " + Quote(big) +
      ".tmp-* >/dev/null 2>&1 && break; sleep 0.05; done; sleep 0.3; "
      "kill -INT $pid; wait $pid";
  const std::string script_path = Path("interrupt.sh");
  std::ofstream(script_path) << script << "\n";
  const int status = std::system(("bash " + Quote(script_path)).c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const std::string err = ReadFileToString(Path("err.txt"));
  EXPECT_NE(err.find("interrupted"), std::string::npos) << err;
  EXPECT_EQ(EntriesStartingWith("big"), 0);
}

TEST_F(SynthToolsTest, SynthRejectsBadOptions) {
  const ToolRun run =
      Run("slamdb_synth", "--out " + Quote(Path("x")) + " --frames 0");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("--frames"), std::string::npos) << run.err;
  const ToolRun missing = Run(
      "slamdb_synth", "--out " + Quote(Path("no/such/dir/x")) + " --frames 1");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("does not exist"), std::string::npos)
      << missing.err;
  const ToolRun period =
      Run("slamdb_synth", "--out " + Quote(Path("x")) + " --loop-period 10");
  EXPECT_EQ(period.exit_code, 2);
  EXPECT_NE(period.err.find("--loop-period requires --loop"), std::string::npos) << period.err;
  const ToolRun short_period =
      Run("slamdb_synth", "--out " + Quote(Path("x")) + " --loop --loop-period 0.5");
  EXPECT_EQ(short_period.exit_code, 2);
  EXPECT_NE(short_period.err.find("--loop-period must be at least 1 s"), std::string::npos)
      << short_period.err;
  EXPECT_EQ(EntriesStartingWith("x"), 0);
}

TEST_F(SynthToolsTest, BadSpecsFailWithTheSpecAndNoOutput) {
  ASSERT_EQ(Run("slamdb_synth", "--out " + Quote(Path("seq")) +
                                    " --frames 8 --width 160 --height 120")
                .exit_code,
            0);
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"blur:x:3"}, "blur:x:3"},
      {{"teleport:1:2"}, "teleport:1:2"},
      {{"blur:5:10"}, "blur:5:10"},
      {{"standby:8:2"}, "standby:8:2"},
      {{"rotation:2:3:120"}, "rotation:2:3:120"},
      {{"blur:2:3", "dark:3:2"}, "dark:3:2"},
      {{"blur:1:3", "standby:2:2"}, "standby:2:2"},
  };
  for (const auto& [specs, named] : cases) {
    std::string args =
        "--in " + Quote(Path("seq")) + " --out " + Quote(Path("out"));
    for (const std::string& s : specs) args += " --spec " + Quote(s);
    const ToolRun run = Run("slamdb_perturb", args);
    EXPECT_EQ(run.exit_code, 1) << named;
    EXPECT_NE(run.err.find("'" + named + "'"), std::string::npos) << run.err;
    EXPECT_EQ(run.err.find('\n'), run.err.size() - 1)
        << "one line: " << run.err;
    EXPECT_EQ(EntriesStartingWith("out"), 0) << named;
  }
  const ToolRun missing =
      Run("slamdb_perturb", "--in " + Quote(Path("nope")) + " --out " +
                                Quote(Path("out")) + " --spec blur:0:1");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find(Path("nope")), std::string::npos) << missing.err;
  EXPECT_EQ(EntriesStartingWith("out"), 0);
}

// Reads perturbations.json and checks what every perturbation must satisfy:
// the frame list matches rgb.txt, indices are consecutive, timestamps
// strictly increase, "degraded" is exactly the perturbed frames, and the
// segments cover their frames.
Json CheckPerturbationsJson(const std::string& dir, const Dataset& out,
                            int expected_frames) {
  Json json;
  const std::string text = ReadFileToString(dir + "/perturbations.json");
  EXPECT_TRUE(JsonParser(text).Parse(&json))
      << "not JSON: " << text.substr(0, 200);
  const std::vector<Json>& frames = json["frames"].array;
  EXPECT_EQ(static_cast<int>(json["output_frames"].number), expected_frames);
  EXPECT_EQ(static_cast<int>(frames.size()), expected_frames);
  EXPECT_EQ(out.frames.size(), frames.size());
  for (size_t k = 0; k < frames.size() && k < out.frames.size(); ++k) {
    const Json& f = frames[k];
    EXPECT_EQ(f["output_index"].number, k);
    EXPECT_NEAR(f["timestamp"].number, out.frames[k].timestamp, 1e-6);
    EXPECT_EQ(f["image"].string, out.frames[k].image_path);
    EXPECT_EQ(f["degraded"].boolean, f["kind"].string != "none") << k;
    if (k > 0) {
      EXPECT_GT(out.frames[k].timestamp, out.frames[k - 1].timestamp) << k;
    }
  }
  for (const Json& seg : json["segments"].array) {
    const int first = static_cast<int>(seg["output_first"].number);
    const int count = static_cast<int>(seg["output_count"].number);
    EXPECT_GT(count, 0);
    for (int k = first;
         k < first + count && k < static_cast<int>(frames.size()); ++k) {
      EXPECT_EQ(frames[k]["kind"].string, seg["kind"].string) << k;
    }
  }
  return json;
}

double MeanAbsDiff(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  return cv::mean(d, mask)[0];
}

// On a synthetic sequence the written ground truth of a synthesized frame
// can be checked against the scene itself: rendering the scene at that pose
// must give the frame (up to the warp's resampling) on its valid pixels.
TEST_F(SynthToolsTest, PerturbedSynthGroundTruthMatchesAFreshRender) {
  ASSERT_EQ(Run("slamdb_synth", "--out " + Quote(Path("seq")) + " " +
                                    kSynthSmall + " --distortion")
                .exit_code,
            0);
  const ToolRun run =
      Run("slamdb_perturb",
          "--in " + Quote(Path("seq")) + " --out " + Quote(Path("out")) +
              " --spec standby:0:3:0.5 --spec rotation:5:5:12 --spec blur:10:2 "
              "--spec dark:12:1 --spec noise:13:1 --spec occlusion:14:2 "
              "--spec object:16:3 --seed 9");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const Dataset in = OpenDataset(Path("seq"));
  const Dataset out = OpenDataset(Path("out"));
  const Json json = CheckPerturbationsJson(Path("out"), out, 28);
  ASSERT_FALSE(out.groundtruth_path.empty());
  const std::vector<StampedPose> gt = ReadTumTrajectory(out.groundtruth_path);
  ASSERT_EQ(gt.size(), 28u);

  const Camera camera = out.camera->camera;
  const SynthScene scene = MakeRoomScene(5);
  const SceneRenderer renderer(&scene, camera);
  int synthesized = 0;
  double max_err_gt = 0, min_ratio = 1e9;
  for (size_t k = 0; k < gt.size(); ++k) {
    const Json& f = json["frames"].array[k];
    EXPECT_NEAR(gt[k].timestamp, out.frames[k].timestamp, 1e-6);
    const std::string kind = f["kind"].string;
    if (kind != "rotation" && kind != "standby") {
      // Poses unchanged: exactly the scene's path at the source frame.
      const Rigid3d src = RoomCameraPose(
          in.frames[static_cast<int>(f["source_index"].number)].timestamp);
      EXPECT_LT((gt[k].world_from_cam.translation - src.translation).norm(),
                1e-8);
      EXPECT_LT(RotationAngleDeg(gt[k].world_from_cam.rotation, src.rotation),
                1e-6);
      continue;
    }
    ++synthesized;
    cv::Mat image, source;
    std::string error;
    ASSERT_TRUE(ReadGreyImage(out.ImagePath(k), &image, &error)) << error;
    const int s = static_cast<int>(f["source_index"].number);
    const Rigid3d src_pose = RoomCameraPose(in.frames[s].timestamp);
    EXPECT_LT((gt[k].world_from_cam.translation - src_pose.translation).norm(),
              1e-8);
    const cv::Mat at_gt = renderer.Render(gt[k].world_from_cam);
    const cv::Mat at_src = renderer.Render(src_pose);
    cv::Mat mask = image > 0;
    cv::erode(mask, mask, cv::Mat(), cv::Point(-1, -1), 2);
    const double err_gt = MeanAbsDiff(image, at_gt, mask);
    const double err_src = MeanAbsDiff(image, at_src, mask);
    const double rotation_deg = f["rotation_deg"].number;
    EXPECT_NEAR(
        RotationAngleDeg(gt[k].world_from_cam.rotation, src_pose.rotation),
        rotation_deg, 1e-6);
    max_err_gt = std::max(max_err_gt, err_gt);
    EXPECT_LT(err_gt, 6.0) << "frame " << k << " " << kind;
    if (kind == "rotation" && rotation_deg > 3) {
      EXPECT_GT(err_src, 3 * err_gt) << "frame " << k;
      min_ratio = std::min(min_ratio, err_src / err_gt);
    }
  }
  EXPECT_EQ(synthesized, 8);
  RecordProperty("max_mean_abs_diff_to_render_at_gt",
                 std::to_string(max_err_gt));
  RecordProperty("min_error_ratio_source_vs_gt", std::to_string(min_ratio));
}

// vamr_desk: frames left alone keep their image bytes and ground-truth rows
// (shifted); inserted frames keep the source position; standby motion stays
// under the bound.
TEST_F(SynthToolsTest, PerturbRealSequence) {
  const std::string seq = std::string(SLAMDB_SHARED_DATA_DIR) + "/vamr_desk";
  if (!IsDirectory(seq)) GTEST_SKIP() << seq << " not present";
  const ToolRun run =
      Run("slamdb_perturb",
          "--in " + Quote(seq) + " --out " + Quote(Path("out")) +
              " --frames 60 --spec standby:0:10 --spec rotation:20:12 --spec "
              "blur:30:5"
              " --spec occlusion:40:4 --spec object:45:10 --seed 1");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const Dataset in = OpenDataset(seq);
  const Dataset out = OpenDataset(Path("out"));
  const Json json = CheckPerturbationsJson(Path("out"), out, 82);
  EXPECT_EQ(json["segments"].array.size(), 5u);
  EXPECT_EQ(json["input"].string, seq);
  std::map<std::string, int> kinds;
  for (const Json& f : json["frames"].array) ++kinds[f["kind"].string];
  EXPECT_EQ(kinds["standby"], 10);
  EXPECT_EQ(kinds["rotation"], 12);
  EXPECT_EQ(kinds["blur"], 5);
  EXPECT_EQ(kinds["occlusion"], 4);
  EXPECT_EQ(kinds["object"], 10);
  EXPECT_EQ(kinds["none"], 41);

  const std::vector<StampedPose> gt_in = ReadTumTrajectory(in.groundtruth_path);
  const std::vector<StampedPose> gt_out =
      ReadTumTrajectory(out.groundtruth_path);
  auto find = [](const std::vector<StampedPose>& gt,
                 double t) -> const StampedPose* {
    for (const StampedPose& p : gt) {
      if (std::abs(p.timestamp - t) < 1e-6) return &p;
    }
    return nullptr;
  };
  const Camera& camera = out.camera->camera;
  const double period = json["frame_period_s"].number;
  EXPECT_NEAR(period, 1 / 30.0, 1e-9);  // camera.yaml's fps.
  for (size_t k = 0; k < out.frames.size(); ++k) {
    const Json& f = json["frames"].array[k];
    const int s = static_cast<int>(f["source_index"].number);
    const std::string kind = f["kind"].string;
    const StampedPose* src = find(gt_in, in.frames[s].timestamp);
    const StampedPose* dst = find(gt_out, out.frames[k].timestamp);
    ASSERT_NE(src, nullptr) << k;
    ASSERT_NE(dst, nullptr) << k;
    // Output frame k of source s comes k - s frame periods later (every
    // output frame before it that is not an input frame was inserted).
    EXPECT_NEAR(out.frames[k].timestamp,
                in.frames[s].timestamp + (static_cast<int>(k) - s) * period,
                1.5e-6)
        << k;
    EXPECT_LT(
        (dst->world_from_cam.translation - src->world_from_cam.translation)
            .norm(),
        1e-9)
        << k;
    const double angle = RotationAngleDeg(dst->world_from_cam.rotation,
                                          src->world_from_cam.rotation);
    if (kind == "none" || kind == "blur" || kind == "occlusion" ||
        kind == "object") {
      EXPECT_LT(angle, 1e-6) << k;
    }
    if (kind == "none") {
      EXPECT_EQ(ReadFileToString(out.ImagePath(k)),
                ReadFileToString(in.ImagePath(s)))
          << k;
    }
    if (kind == "rotation") {
      EXPECT_LE(angle, 15 + 1e-6) << k;
    }
    if (kind == "standby") {
      // Largest pixel motion of the pose change, on a dense grid.
      const Eigen::Quaterniond src_from_out =
          src->world_from_cam.rotation.conjugate() *
          dst->world_from_cam.rotation;
      double max_px = 0;
      for (int v = 0; v < camera.height; v += 4) {
        for (int u = 0; u < camera.width; u += 4) {
          const Eigen::Vector2d n = camera.ImageToNormalized({u, v});
          const Eigen::Vector3d r =
              src_from_out * Eigen::Vector3d(n.x(), n.y(), 1);
          const Eigen::Vector2d p =
              camera.NormalizedToImage(r.head<2>() / r.z());
          max_px = std::max(max_px, (p - Eigen::Vector2d(u, v)).norm());
        }
      }
      EXPECT_LE(max_px, 0.3) << k;
      EXPECT_GT(max_px, 0.05) << k;
    }
  }
  // Rotation frames go out to 15 degrees; valid fractions recorded.
  for (const Json& seg : json["segments"].array) {
    if (seg["kind"].string != "rotation") continue;
    EXPECT_NEAR(seg["max_rotation_deg"].number, 15, 1e-6);
    EXPECT_GT(seg["min_valid_fraction"].number, 0.5);
    EXPECT_LT(seg["min_valid_fraction"].number, 1.0);
  }
  // Occlusion: 80% of the columns one flat grey.
  const int occluded = 40 + 22;
  cv::Mat image;
  std::string error;
  ASSERT_TRUE(ReadGreyImage(out.ImagePath(occluded), &image, &error)) << error;
  EXPECT_EQ(json["frames"].array[occluded]["kind"].string, "occlusion");
  cv::Scalar mean, stddev;
  cv::meanStdDev(
      image.colRange(0, static_cast<int>(std::lround(0.8 * image.cols))), mean,
      stddev);
  EXPECT_EQ(stddev[0], 0.0);
}

// euroc_v101_static: epoch timestamps survive into perturbations.json, and
// with ground truth only on later frames, frames without a source row (the
// standby frames inserted before frame 0) get none, the others keep theirs.
TEST_F(SynthToolsTest, PerturbKeepsEpochTimestampsAndPartialGroundTruth) {
  const std::string seq =
      std::string(SLAMDB_SHARED_DATA_DIR) + "/euroc_v101_static";
  if (!IsDirectory(seq)) GTEST_SKIP() << seq << " not present";
  const ToolRun run = Run(
      "slamdb_perturb", "--in " + Quote(seq) + " --out " + Quote(Path("out")) +
                            " --spec standby:0:5 --spec "
                            "rotation:40:6:10 --spec noise:60:3");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const Dataset in = OpenDataset(seq);
  const Dataset out = OpenDataset(Path("out"));
  const Json json = CheckPerturbationsJson(Path("out"), out, 95 + 11);
  EXPECT_GT(out.frames[0].timestamp, 1.4e9);
  const std::vector<StampedPose> gt_in = ReadTumTrajectory(in.groundtruth_path);
  const std::vector<StampedPose> gt_out =
      ReadTumTrajectory(out.groundtruth_path);
  int with_gt = 0;
  for (size_t k = 0; k < out.frames.size(); ++k) {
    const Json& f = json["frames"].array[k];
    bool row = false;
    for (const StampedPose& p : gt_out) {
      row |= std::abs(p.timestamp - out.frames[k].timestamp) < 1e-6;
    }
    EXPECT_EQ(f["has_groundtruth"].boolean, row) << k;
    with_gt += row;
    if (f["kind"].string == "standby") {
      EXPECT_FALSE(row) << k;
    }
  }
  // Every input row plus one per rotation frame (its source has a row).
  EXPECT_EQ(gt_out.size(), gt_in.size() + 6);
  EXPECT_EQ(with_gt, static_cast<int>(gt_out.size()));
}

}  // namespace
}  // namespace slamdb
