// slamdb_db_bench; see src/app/db_bench_tool.h.
#include "app/db_bench_tool.h"

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "app/cli.h"
#include "db/database.h"
#include "db/database_writer.h"
#include "features/orb_extractor.h"
#include "io/dataset.h"
#include "io/image.h"
#include "util/check.h"
#include "util/output_path.h"
#include "util/string_util.h"
#include "util/timer.h"

namespace slamdb {
namespace {

constexpr char kProgram[] = "slamdb_db_bench";
constexpr int kMatchesPerFrame = 300;
constexpr int kPointMatchesPerFrame = 300;
constexpr int kMapPoints = 5000;  // Point ids the point matches draw from.

struct BenchOptions {
  std::string dataset;
  int frames = 100;
  std::vector<int> features = {1000, 2000};
  std::string db_dir;
  DatabaseWriterOptions writer;
  bool Check() const {
    return !dataset.empty() && frames > 0 && !features.empty() &&
           std::all_of(features.begin(), features.end(), [](int f) { return f > 0; }) &&
           writer.Check();
  }
};

// One table row.
struct BenchResult {
  int features = 0;
  double keypoints_per_frame = 0;
  double extract_ms = 0;      // Per frame.
  double enqueue_ms = 0;      // Per frame, on the producer thread.
  double enqueue_max_ms = 0;  // Worst single PushFrame.
  double enqueue_cpu_ms = 0;  // Per frame, CPU time of the producer thread.
  double writer_ms = 0;       // Per frame, on the writer thread.
  int64_t commits = 0;
  double bytes_per_frame = 0;
  double sync_ms = 0;  // Per frame, one transaction each, on the caller.
  double sync_bytes_per_frame = 0;
};

// A temporary database path; the file and its WAL siblings are removed when
// this goes out of scope, whatever happened.
class ScratchDatabase {
 public:
  ScratchDatabase(const std::string& dir, const std::string& name)
      : path_(JoinPath(dir, "slamdb_db_bench_" + std::to_string(getpid()) + "_" + name +
                                ".db")) {}
  ~ScratchDatabase() {
    for (const char* suffix : {"", "-wal", "-shm", "-journal"}) {
      std::remove((path_ + suffix).c_str());
    }
  }
  ScratchDatabase(const ScratchDatabase&) = delete;
  ScratchDatabase& operator=(const ScratchDatabase&) = delete;

  const std::string& path() const { return path_; }
  double Bytes() const { return static_cast<double>(std::filesystem::file_size(path_)); }

 private:
  std::string path_;
};

std::vector<int> ParseFeatureCounts(const std::string& text) {
  std::vector<int> counts;
  for (const std::string& field : SplitFields(text, ",")) {
    const std::optional<long long> n = ParseInt(field);
    if (!n || *n <= 0 || *n > 1000000) {
      throw UsageError("--features needs positive integers, got '" + field + "'");
    }
    counts.push_back(static_cast<int>(*n));
  }
  if (counts.empty()) throw UsageError("--features needs at least one count");
  return counts;
}

// The run, camera and map rows the frames refer to (not timed).
void WriteParents(const BenchOptions& options, const Camera& camera, Database* db) {
  RunInfo run;
  run.program_version = "slamdb_db_bench";
  run.dataset_path = options.dataset;
  run.config_yaml = "db_bench: {frames: " + std::to_string(options.frames) + "}\n";
  db->WriteRun(run);
  THROW_CHECK_EQ(db->WriteCamera(camera), 1);
  db->WriteMap({0, 0, MapReason::kInit});
}

// A tracked frame as the tracker would record it: the extracted features,
// matches to the previous frame, 2D-3D matches and a pose.
FrameRecord MakeRecord(frame_t frame_id, const DatasetFrame& frame, double extract_ms,
                       std::vector<Keypoint> keypoints, std::vector<uint8_t> descriptors,
                       size_t previous_keypoints, std::mt19937* rng) {
  FrameRecord r;
  r.frame_id = frame_id;
  r.camera_id = 1;
  r.timestamp = frame.timestamp;
  r.image_path = frame.image_path;
  r.status = FrameStatus::kTracked;
  r.reason = FailureReason::kNone;
  r.map_id = 0;
  const double s = static_cast<double>(frame_id);
  const Rigid3d pose(Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * s, Eigen::Vector3d::UnitY())),
                     Eigen::Vector3d(0.02 * s, 0.001 * s, 0.0));
  r.cam_from_world = pose;
  r.rough_cam_from_world = Rigid3d(pose.rotation, pose.translation + Eigen::Vector3d(0.003, 0, 0));
  r.extract_ms = extract_ms;
  r.track_ms = extract_ms;
  r.is_keyframe = frame_id % 5 == 0;

  const size_t n = keypoints.size();
  std::vector<int32_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), *rng);
  if (frame_id > 0 && previous_keypoints > 0) {
    FrameMatches m;
    m.other_frame_id = frame_id - 1;
    m.kind = "reference";
    std::uniform_int_distribution<int32_t> other(0, static_cast<int32_t>(previous_keypoints) - 1);
    const size_t count = std::min<size_t>({kMatchesPerFrame, n, previous_keypoints});
    for (size_t i = 0; i < count; ++i) m.pairs.emplace_back(order[i], other(*rng));
    r.frame_matches.push_back(std::move(m));
  }
  std::shuffle(order.begin(), order.end(), *rng);
  std::uniform_int_distribution<point3d_t> point(0, kMapPoints - 1);
  const size_t count = std::min<size_t>(kPointMatchesPerFrame, n);
  for (size_t i = 0; i < count; ++i) r.point_matches.push_back({order[i], point(*rng)});
  r.num_matched_points = static_cast<int>(count);
  r.keypoints = std::move(keypoints);
  r.descriptors = std::move(descriptors);
  return r;
}

BenchResult RunOne(const BenchOptions& options, const Dataset& dataset, const Camera& camera,
                   int num_features) {
  OrbOptions orb_options;
  orb_options.num_features = num_features;
  const OrbExtractor extractor(orb_options);
  const int n = std::min<int>(options.frames, static_cast<int>(dataset.frames.size()));
  BenchResult result;
  result.features = num_features;

  // Threaded: extraction (the SLAM thread's work) runs while the writer
  // thread stores the previous frames.
  std::vector<FrameRecord> records;
  records.reserve(n);
  {
    ScratchDatabase scratch(options.db_dir, std::to_string(num_features) + "_writer");
    {
      Database db(scratch.path(), Database::Mode::kCreate);
      WriteParents(options, camera, &db);
      DatabaseWriter writer(&db, options.writer, /*threaded=*/true);
      std::mt19937 rng(7);
      size_t previous_keypoints = 0;
      for (int i = 0; i < n; ++i) {
        const std::string image_path = dataset.ImagePath(i);
        cv::Mat grey;
        std::string error;
        if (!ReadGreyImage(image_path, &grey, &error)) {
          throw InputError(image_path + ": " + error);
        }
        std::vector<Keypoint> keypoints;
        std::vector<uint8_t> descriptors;
        const Timer extract_timer;
        extractor.Extract(grey, camera, &keypoints, &descriptors);
        const double extract_ms = extract_timer.ElapsedMs();
        result.extract_ms += extract_ms;
        result.keypoints_per_frame += static_cast<double>(keypoints.size());
        const size_t num_keypoints = keypoints.size();
        records.push_back(MakeRecord(i, dataset.frames[i], extract_ms, std::move(keypoints),
                                     std::move(descriptors), previous_keypoints, &rng));
        previous_keypoints = num_keypoints;
        FrameRecord copy = records.back();  // Kept for the baseline; not timed.
        const double cpu_start_ms = ThreadCpuMs();
        const Timer enqueue_timer;
        writer.PushFrame(std::move(copy));
        const double enqueue_ms = enqueue_timer.ElapsedMs();
        result.enqueue_cpu_ms += ThreadCpuMs() - cpu_start_ms;
        result.enqueue_ms += enqueue_ms;
        result.enqueue_max_ms = std::max(result.enqueue_max_ms, enqueue_ms);
      }
      writer.Close();
      THROW_CHECK_EQ(writer.frames_written(), n);
      result.writer_ms = writer.busy_ms() / n;
      result.commits = writer.commits();
    }  // Closing the connection checkpoints the WAL into the file.
    result.bytes_per_frame = scratch.Bytes() / n;
  }
  result.extract_ms /= n;
  result.enqueue_ms /= n;
  result.enqueue_cpu_ms /= n;
  result.keypoints_per_frame /= n;

  // Baseline: the same records, one transaction per frame, on this thread.
  {
    ScratchDatabase scratch(options.db_dir, std::to_string(num_features) + "_sync");
    {
      Database db(scratch.path(), Database::Mode::kCreate);
      WriteParents(options, camera, &db);
      for (const FrameRecord& record : records) {
        const Timer timer;
        Database::Transaction transaction(&db);
        db.WriteFrame(record);
        transaction.Commit();
        result.sync_ms += timer.ElapsedMs();
      }
    }
    result.sync_bytes_per_frame = scratch.Bytes() / n;
  }
  result.sync_ms /= n;
  return result;
}

int Run(int argc, char** argv) {
  ArgParser args(kProgram,
                 "Prints the database write cost per frame next to the ORB extraction time: what "
                 "the SLAM thread pays to hand a frame to the writer thread, the writer thread's "
                 "own cost and the bytes per frame.");
  args.AddOption("dataset", "image sequence (any layout OpenDataset reads)");
  args.AddOption("frames", "frames to use from the start (default 100)");
  args.AddOption("features", "comma-separated ORB feature counts (default 1000,2000)");
  args.AddOption("db-dir", "folder for the temporary databases (default: system temp)");
  args.Required("dataset");
  if (!args.ParseOrPrintHelp(argc, argv)) return 0;
  BenchOptions options;
  options.dataset = args.Get("dataset");
  options.frames = args.GetInt("frames", options.frames);
  if (options.frames <= 0) throw UsageError("--frames must be positive");
  if (auto features = args.GetOptional("features")) {
    options.features = ParseFeatureCounts(*features);
  }
  options.db_dir =
      args.GetOptional("db-dir").value_or(std::filesystem::temp_directory_path().string());
  if (!IsDirectory(options.db_dir)) throw InputError(options.db_dir + ": no such folder");
  THROW_CHECK(options.Check());

  const Dataset dataset = OpenDataset(options.dataset);
  if (dataset.frames.empty()) throw InputError(options.dataset + ": no frames");
  if (!dataset.camera) {
    throw InputError(options.dataset + ": no camera calibration (camera.yaml) found");
  }
  Camera camera = dataset.camera->camera;
  if (camera.width == 0 || camera.height == 0) {  // KITTI: size from the images.
    cv::Mat grey;
    std::string error;
    if (!ReadGreyImage(dataset.ImagePath(0), &grey, &error)) {
      throw InputError(dataset.ImagePath(0) + ": " + error);
    }
    camera.width = grey.cols;
    camera.height = grey.rows;
  }
  const int n = std::min<int>(options.frames, static_cast<int>(dataset.frames.size()));

  std::printf("%s: %s, %d frames; writer batches of %d frames or %.0f ms; "
              "times in ms per frame\n",
              kProgram, options.dataset.c_str(), n, options.writer.batch_frames,
              options.writer.batch_ms);
  std::printf("%8s %9s %10s %10s %11s %11s %9s %7s %11s %8s %11s\n", "features",
              "keypoints", "extract_ms", "enqueue_ms", "enqueue_max", "enqueue_cpu",
              "writer_ms", "commits", "bytes/frame", "sync_ms", "sync_bytes");
  for (int features : options.features) {
    const BenchResult r = RunOne(options, dataset, camera, features);
    std::printf("%8d %9.0f %10.2f %10.4f %11.4f %11.4f %9.3f %7lld %11.0f %8.3f %11.0f\n",
                r.features, r.keypoints_per_frame, r.extract_ms, r.enqueue_ms,
                r.enqueue_max_ms, r.enqueue_cpu_ms, r.writer_ms,
                static_cast<long long>(r.commits),
                r.bytes_per_frame, r.sync_ms, r.sync_bytes_per_frame);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int RunSlamdbDbBench(int argc, char** argv) {
  return RunTool(kProgram, [&] { return Run(argc, argv); });
}

}  // namespace slamdb
