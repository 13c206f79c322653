#include "app/run_tool.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include "app/cli.h"
#include "app/config.h"
#include "app/estimate_io.h"
#include "app/run_sequence.h"
#include "app/run_summary.h"
#include "app/self_calibration.h"
#include "app/slam_system.h"
#include "db/database.h"
#include "eval/trajectory_eval.h"
#include "io/camera_file.h"
#include "io/dataset.h"
#include "io/image.h"
#include "io/trajectory.h"
#include "util/check.h"
#include "util/json.h"
#include "util/output_path.h"
#include "util/log.h"
#include "util/timer.h"

#ifndef SLAMDB_VERSION
#define SLAMDB_VERSION "unknown"
#endif

namespace slamdb {

namespace {

constexpr char kProgram[] = "slamdb_run";

// The status line of a run: frames done/total, frame rate, frames by
// status, current map; redrawn at most every 0.2 s on a terminal (a line
// every 2 s elsewhere) and on the last frame.
class ProgressLine {
 public:
  void Update(const RunProgress& p) {
    const bool last = p.frames_done == p.frames_total;
    if (!last && since_draw_.ElapsedSeconds() < interval_s_) return;
    since_draw_.Restart();
    const double fps = p.elapsed_s > 0 ? p.frames_done / p.elapsed_s : 0;
    char buf[256];
    std::snprintf(buf, sizeof(buf),
                  "%s: frame %zu/%zu  %.1f fps  tracked %lld  recovered %lld  "
                  "lost %lld  map %s",
                  kProgram, p.frames_done, p.frames_total, fps,
                  static_cast<long long>(p.counts.tracked),
                  static_cast<long long>(p.counts.recovered),
                  static_cast<long long>(p.counts.lost),
                  p.counts.map_id == kInvalidMapId
                      ? "-"
                      : std::to_string(p.counts.map_id).c_str());
    SetStatusLine(buf);
  }
  void Finish() { ClearStatusLine(); }
  ~ProgressLine() { ClearStatusLine(); }  // Also when the run throws.

 private:
  Timer since_draw_;
  const double interval_s_ = StderrIsTerminal() ? 0.2 : 2.0;
};

// "out.txt" -> "out_keyframes.txt".
std::string KeyframePath(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) {
    return path + "_keyframes";
  }
  return path.substr(0, dot) + "_keyframes" + path.substr(dot);
}

void WriteTrajectories(const std::vector<FrameRow>& rows,
                       const std::string& all_path,
                       const std::string& keyframe_path) {
  std::vector<StampedPose> all, keyframes;
  for (const FrameRow& row : rows) {
    if (!row.cam_from_world) continue;
    const StampedPose p{row.timestamp, row.cam_from_world->Inverse()};
    all.push_back(p);
    if (row.is_keyframe) keyframes.push_back(p);
  }
  WriteTumTrajectory(all_path, all,
                     "slamdb_run: every frame with a pose (status in the database)");
  WriteTumTrajectory(keyframe_path, keyframes, "slamdb_run: keyframes");
}

// One pass of --self-calibrate: `camera` over the dataset prefix of
// `options` into `pass_db` (replaced), then RefineIntrinsics over its largest
// map; nullopt with `failure` set when it gives no camera.
std::optional<RunCalibration> CalibrationPass(const Dataset& dataset, const Camera& camera,
                                              const SlamdbConfig& config, const RunInfo& run,
                                              const std::string& pass_db,
                                              const SequenceRunOptions& options,
                                              const IntrinsicsRefinementOptions& refinement,
                                              std::string* failure) {
  RemoveDatabaseFiles(pass_db);
  RunSequence(dataset, camera, config, run, pass_db, options);
  const Database db(pass_db, Database::Mode::kReadOnly);
  if (db.ReadMaps().empty()) {
    *failure = "the pass made no map";
    return std::nullopt;
  }
  RunCalibration c = CalibrateFromRun(db, std::nullopt, refinement);
  if (!c.result.success) {
    *failure = c.result.failure;
    return std::nullopt;
  }
  return c;
}

// slamdb_run --self-calibrate: passes over the dataset, or over its first
// `calibration_frames` frames when > 0 (sequential, no recovery, into a
// database next to `db_path` that is removed again), each refining the
// camera it ran with over its largest map (fx, cx, cy and, unless
// `refinement` holds them, k1, k2), until the refinement keeps the camera
// (CameraConverged) or after `max_passes`. A map made with a wrong camera
// refines it only part of the way, hence several passes for a guessed one:
// kitti00_200 from 745 and no distortion: 721, then 718.2 (true 718.9) and
// k1 0.022, 0.024; vamr_desk from 451: 411, 389, 387, 387, 393, 395 with k1
// -0.12 ... -0.23 (true 421, -0.30; docs/usage.md). Focal length alone,
// without the distortion, did not converge on vamr_desk: 451 -> 431 -> 419
// -> 395 -> 391 -> 375 -> 359. Returns the last refined camera, nothing
// when the first pass fails (said on stdout); prints each pass.
std::optional<Camera> SelfCalibrate(const Dataset& dataset, const Camera& camera,
                                    const SlamdbConfig& config, const RunInfo& run,
                                    const std::string& db_path, size_t calibration_frames,
                                    int max_passes,
                                    const IntrinsicsRefinementOptions& refinement,
                                    SequenceRunOptions options) {
  const std::string pass_db = db_path + ".calibration-pass";
  struct Remover {
    std::string path;
    ~Remover() { RemoveDatabaseFiles(path); }
  } remover{pass_db};
  options.system.sequential = true;
  options.system.recovery = false;
  options.realtime = false;
  options.on_frame = nullptr;
  if (calibration_frames > 0 &&
      (options.max_frames == 0 || calibration_frames < options.max_frames)) {
    options.max_frames = calibration_frames;
  }
  const size_t pass_frames = options.max_frames > 0
                                 ? std::min(options.max_frames, dataset.frames.size())
                                 : dataset.frames.size();
  Camera pass_camera = camera;
  std::optional<Camera> refined;
  for (int pass = 1; pass <= max_passes; ++pass) {
    const Timer timer;
    std::string failure;
    const std::optional<RunCalibration> c =
        CalibrationPass(dataset, pass_camera, config, run, pass_db, options, refinement,
                        &failure);
    if (!c) {
      std::printf("self-calibration  pass %d failed (%s) in %.1f s; %s\n", pass,
                  failure.c_str(), timer.ElapsedSeconds(),
                  pass == 1 ? "the given camera is used" : "the last refined camera is used");
      break;
    }
    const Camera& r = c->result.camera;
    std::printf(
        "self-calibration  pass %d (%zu frames) and refinement %.1f s, map %lld (%zu "
        "keyframes): fx %.3f -> %.3f, fy %.3f -> %.3f, cx %.3f -> %.3f, cy %.3f -> %.3f, "
        "k1 %.4f -> %.4f, k2 %.4f -> %.4f\n",
        pass, pass_frames, timer.ElapsedSeconds(), static_cast<long long>(c->map_id),
        c->num_keyframes, pass_camera.fx, r.fx, pass_camera.fy, r.fy, pass_camera.cx, r.cx,
        pass_camera.cy, r.cy, pass_camera.k1, r.k1, pass_camera.k2, r.k2);
    refined = r;
    if (CameraConverged(pass_camera, r)) break;
    pass_camera = r;
  }
  return refined;
}

}  // namespace

int RunSlamdbRun(int argc, char** argv) {
  return RunTool(kProgram, [&]() {
    ArgParser args(kProgram,
                   "Runs the monocular SLAM on an image sequence or a video: writes the "
                   "database, one row per input frame, and prints the run's summary. Tracking, "
                   "local mapping, the recovery worker and the database writer run in threads "
                   "of their own. Needs "
                   "--dataset and --db, or --resume alone. See docs/tools.md.");
    args.AddOption("dataset",
                   "image sequence (rgb.txt, EuRoC, KITTI or a folder of images) or a video "
                   "file (.mp4 .m4v .mov .avi .mkv .webm)");
    args.AddOption("camera",
                   "camera file (default: the dataset's own; without one, a guessed pinhole "
                   "camera, refined by --self-calibrate)");
    args.AddOption("config", "parameters (YAML, see config/slamdb.yaml)");
    args.AddOption("db", "output database (must not exist unless --overwrite)");
    args.AddOption("resume",
                   "go on with the unfinished (killed or stopped) run in this "
                   "database: its dataset, camera and config, from its first "
                   "missing frame, relocalizing in its map");
    args.AddOption("map",
                   "localize in the map of this finished run's database and go on "
                   "mapping in it; OUT.db starts as its copy");
    args.AddOption("map-id", "the map of --map to load (default: the one with the "
                             "most keyframes)");
    args.AddOption("trajectory", "write a TUM trajectory of every posed frame");
    args.AddOption("gt", "ground truth (TUM) for ATE/RPE in the summary");
    args.AddOption("summary-json", "write the summary as JSON");
    args.AddOption("fps",
                   "frame rate of a plain image folder (default: its camera.yaml's, else 30) "
                   "or of a video (default: its own frame times)");
    args.AddOption("max-frames", "process only the first N frames");
    args.AddFlag("sequential", "run every stage in one thread, deterministically");
    args.AddFlag("db-profile",
                 "after the run, print what each database statement did (executions, rows, "
                 "bytes, time per frame) and the pages written");
    args.AddFlag("realtime", "feed frames at their timestamps");
    args.AddFlag("no-recovery", "do not run the recovery worker");
    args.AddFlag("no-loop-closing",
                 "detect and report loops but do not correct them, nor run the global BA "
                 "after one (mapping.correct_loops and mapping.global_ba false; stored with "
                 "the run's configuration)");
    args.AddOption("recovery-policy",
                   "recovered keyframes allowed per live frame (threaded mode; "
                   "default 1), or 'unlimited': tracking waits for recovery");
    args.AddFlag("self-calibrate",
                 "run the sequence twice: a first, sequential pass without recovery "
                 "whose map refines the camera's fx, cx, cy, k1, k2 (as slamdb_calibrate), "
                 "then the run itself with the refined camera (--resume and --map keep the "
                 "database's camera)");
    args.AddFlag("no-self-calibrate",
                 "keep the guessed camera of a dataset without a camera file as it is");
    args.AddOption("calibration-passes",
                   "with --self-calibrate: passes at most, each run with the camera the last "
                   "refined, until it moves no pixel by 1% of the half diagonal (default: 4 for a guessed "
                   "camera, else 1)");
    args.AddFlag("fixed-distortion",
                 "with --self-calibrate: keep the camera's radial distortion k1, k2 (default: "
                 "refine them with the focal length and principal point)");
    args.AddOption("calibration-frames",
                   "with --self-calibrate (the default without a camera file): the first "
                   "pass covers only the first N frames (default: all)");
    args.AddFlag("overwrite", "replace existing outputs");
    args.AddFlag("progress",
                 "show the progress line on stderr even when it is not a terminal");
    args.AddOption("log-level",
                   "error, warning (default), info (events as they happen) or "
                   "debug (every frame)");
    args.Excludes("resume", "dataset");
    args.Excludes("resume", "db");
    args.Excludes("resume", "config");
    args.Excludes("resume", "no-loop-closing");
    args.Excludes("resume", "camera");
    args.Excludes("resume", "overwrite");
    args.Excludes("resume", "map");
    args.Excludes("resume", "map-id");
    args.Excludes("self-calibrate", "resume");
    args.Excludes("self-calibrate", "map");
    args.Excludes("calibration-frames", "no-self-calibrate");
    args.Needs("map-id", "map");
    args.Excludes("calibration-passes", "no-self-calibrate");
    args.Excludes("fixed-distortion", "no-self-calibrate");
    args.Excludes("self-calibrate", "no-self-calibrate");
    if (!args.ParseOrPrintHelp(argc, argv)) return 0;
    ApplyLogOptions(kProgram, args);
    // Check every input before creating any output.
    int recovery_keyframes_per_frame = 1;
    if (auto policy = args.GetOptional("recovery-policy")) {
      if (*policy == "unlimited") {
        recovery_keyframes_per_frame = 0;
      } else {
        char* end = nullptr;
        const long n = std::strtol(policy->c_str(), &end, 10);
        if (policy->empty() || *end != '\0' || n < 1 || n > 1000000) {
          throw UsageError("--recovery-policy must be 'unlimited' or a positive "
                           "number of keyframes per frame, not '" + *policy + "'");
        }
        recovery_keyframes_per_frame = static_cast<int>(n);
      }
    }
    const std::optional<std::string> resume_db = args.GetOptional("resume");
    bool self_calibrate = args.Has("self-calibrate");
    bool camera_guessed = false;  // No camera file: GuessCameraFromFirstFrame.
    if (args.Has("calibration-passes") && args.GetInt("calibration-passes", 0) < 1) {
      throw UsageError("--calibration-passes must be >= 1");
    }
    int calibration_frames = 0;
    if (args.Has("calibration-frames")) {
      calibration_frames = args.GetInt("calibration-frames", 0);
      if (calibration_frames < 2) throw UsageError("--calibration-frames must be >= 2");
    }
    SlamdbConfig config;
    if (auto path = args.GetOptional("config")) config = LoadConfig(*path);
    if (args.Has("no-loop-closing")) {
      config.mapping.correct_loops = false;
      config.mapping.global_ba = false;
    }
    DatasetOptions dataset_options;
    if (args.Has("fps")) {
      dataset_options.fps = args.GetDouble("fps", 0);
      if (!(*dataset_options.fps > 0)) throw UsageError("--fps must be > 0");
    }
    std::string dataset_dir;
    std::string camera_source;
    Camera camera;
    if (resume_db) {
      const Database db(*resume_db, Database::Mode::kReadOnly);
      const std::optional<RunInfo> run = db.ReadRun();
      if (!run) throw InputError(*resume_db + ": holds no run");
      if (!run->finished_at.empty()) {
        throw InputError(*resume_db + ": the run finished at " + run->finished_at +
                         "; nothing to resume");
      }
      ApplyConfigYaml(run->config_yaml, *resume_db + " (runs.config_yaml)", &config);
      const auto cameras = db.ReadCameras();
      if (cameras.empty()) throw InputError(*resume_db + ": holds no camera");
      camera = cameras.front().second;
      camera_source = *resume_db;
      dataset_dir = run->dataset_path;
    } else {
      dataset_dir = args.Get("dataset");
    }
    const Dataset dataset = OpenDataset(dataset_dir, dataset_options);
    if (resume_db) {
    } else if (auto path = args.GetOptional("camera")) {
      camera = LoadCameraFile(*path).camera;
      camera_source = *path;
    } else if (dataset.camera) {
      camera = dataset.camera->camera;
      camera_source = dataset.camera_path;
    } else if (auto base = args.GetOptional("map")) {
      const auto cameras = Database(*base, Database::Mode::kReadOnly).ReadCameras();
      if (cameras.empty()) throw InputError(*base + ": holds no camera");
      camera = cameras.front().second;
      camera_source = *base;
    } else {
      camera = GuessCameraFromFirstFrame(dataset);
      camera_source = "guessed";
      camera_guessed = true;
      if (!args.Has("no-self-calibrate")) self_calibrate = true;
      LogWarning(dataset.source + ": no camera file; starting from a guessed pinhole (focal " +
                 std::to_string(static_cast<int>(std::lround(camera.fx))) +
                 " px, 0.6 x the larger image side)" +
                 (self_calibrate ? ", refined by --self-calibrate" : ""));
    }
    if (calibration_frames > 0 && !self_calibrate) {
      throw UsageError("--calibration-frames requires --self-calibrate (implied only when the "
                       "dataset has no camera file)");
    }
    const int calibration_passes = args.GetInt("calibration-passes", camera_guessed ? 4 : 1);
    if (dataset.frame_rate_assumed && !resume_db) {
      LogWarning(dataset.source + ": no frame rate given; " +
                 std::to_string(static_cast<int>(kAssumedFrameRate)) +
                 " fps assumed (--fps sets it)");
    }
    PrepareRun(dataset, camera, camera_source, &config);
    const std::optional<std::string> base_map = args.GetOptional("map");
    map_t base_map_id = kInvalidMapId;
    if (args.Has("map-id")) {
      base_map_id = args.GetInt("map-id", 0);
      if (base_map_id < 0) throw UsageError("--map-id must be >= 0");
    }
    if (base_map) {
      std::error_code ec;
      if (std::filesystem::weakly_canonical(*base_map, ec) ==
          std::filesystem::weakly_canonical(args.Get("db"), ec)) {
        throw UsageError("--map and --db name the same file; the new run needs its own database");
      }
      const Database base(*base_map, Database::Mode::kReadOnly);
      base_map_id = CheckBaseMap(base, base_map_id, camera, camera_source, config);
    }
    std::optional<std::vector<GroundTruthPose>> gt;
    if (auto path = args.GetOptional("gt")) gt = ReadGroundTruth(*path);
    const int max_frames = args.GetInt("max-frames", 0);
    if (max_frames < 0) throw UsageError("--max-frames must be >= 0");
    const bool overwrite = args.Has("overwrite");

    std::optional<ScopedOutput> trajectory_out, keyframes_out, json_out;
    if (auto path = args.GetOptional("trajectory")) {
      trajectory_out.emplace(*path, ScopedOutput::Kind::kFile, overwrite);
      keyframes_out.emplace(KeyframePath(*path), ScopedOutput::Kind::kFile, overwrite);
    }
    if (auto path = args.GetOptional("summary-json")) {
      json_out.emplace(*path, ScopedOutput::Kind::kFile, overwrite);
    }
    // Last: it replaces an old database at once. Written in place, so it can
    // be read while the run goes on and a crash leaves the committed frames.
    // A resumed database is never deleted.
    std::optional<ScopedOutput> db_out;
    if (!resume_db) {
      db_out.emplace(args.Get("db"), ScopedOutput::Kind::kInPlaceDatabase, overwrite);
    }
    const std::string db_path = resume_db ? *resume_db : db_out->temp_path();

    const Timer wall;
    RunInfo run;
    run.program_version = SLAMDB_VERSION;
    run.dataset_path = dataset.source;
    run.command_line = args.command_line();
    run.config_yaml = ConfigToYaml(config);
    SequenceRunOptions options;
    options.system.sequential = args.Has("sequential");
    options.system.recovery = !args.Has("no-recovery");
    options.system.recovery_keyframes_per_frame = recovery_keyframes_per_frame;
    options.realtime = args.Has("realtime");
    options.print_db_profile = args.Has("db-profile");
    options.max_frames = static_cast<size_t>(max_frames);
    options.resume = resume_db.has_value();
    if (base_map) {
      options.base_map = *base_map;
      options.base_map_id = base_map_id;
    }
    std::optional<ProgressLine> progress;
    if (args.Has("progress") || StderrIsTerminal()) {
      progress.emplace();
      options.on_frame = [&](const RunProgress& p) { progress->Update(p); };
    }
    bool self_calibrated = false;
    if (self_calibrate) {
      IntrinsicsRefinementOptions refinement;
      refinement.refine_radial_distortion = !args.Has("fixed-distortion");
      if (std::optional<Camera> refined =
              SelfCalibrate(dataset, camera, config, run, db_path,
                            static_cast<size_t>(calibration_frames), calibration_passes,
                            refinement, options)) {
        camera = *refined;
        self_calibrated = true;
      }
    }
    const StageTimes stages =
        RunSequence(dataset, camera, config, run, db_path, options);
    if (progress) progress->Finish();
    const double wall_s = wall.ElapsedSeconds();
    RunSummary summary;
    {
      const Database db(db_path, Database::Mode::kReadOnly);
      const std::vector<FrameRow> rows = db.ReadFrames();
      summary = SummarizeRun(db, rows, wall_s, stages, gt ? &*gt : nullptr);
      summary.camera_origin = camera_source + (self_calibrated ? ", self-calibrated"
                                               : self_calibrate ? ", self-calibration failed"
                                                                : "");
      if (trajectory_out) {
        WriteTrajectories(rows, trajectory_out->temp_path(),
                          keyframes_out->temp_path());
      }
    }
    // The database closed; the process's writes since it started (the
    // self-calibration passes included).
    MeasureRunResources(db_path, nullptr, &summary);
    if (json_out) {
      WriteFileAtomically(json_out->temp_path(), RunSummaryJson(summary));
    }
    if (db_out) db_out->Commit();
    if (trajectory_out) {
      trajectory_out->Commit();
      keyframes_out->Commit();
    }
    if (json_out) json_out->Commit();
    PrintRunSummary(summary);
    return 0;
  });
}

}  // namespace slamdb
