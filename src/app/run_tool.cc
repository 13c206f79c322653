#include "app/run_tool.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <thread>

#include "app/cli.h"
#include "app/config.h"
#include "app/estimate_io.h"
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
#include "util/timer.h"

#ifndef SLAMDB_VERSION
#define SLAMDB_VERSION "unknown"
#endif

namespace slamdb {

namespace {

constexpr char kProgram[] = "slamdb_run";

struct Summary {
  int64_t frames = 0, tracked = 0, recovered = 0, lost = 0;
  std::optional<double> online_tcr, overall_tcr;
  int64_t maps = 0, keyframes = 0, map_points = 0;
  std::optional<double> mean_track_ms, median_track_ms, p95_track_ms;
  // Mean track time over the first and the last tenth of the frames (does
  // the cost grow with the map?).
  std::optional<double> first10_track_ms, last10_track_ms;
  double wall_s = 0;
  std::optional<double> ate_rmse_m, rpe_trans_rmse_m, scale;
  // ATE of the tracked and of the recovered frames alone (same alignment).
  std::optional<double> ate_tracked_rmse_m, ate_recovered_rmse_m;
  StageTimes stages;
};

// Mean, median and 95th percentile of the track times.
void TrackTimeStats(std::vector<double> ms, Summary* s) {
  if (ms.empty()) return;
  std::sort(ms.begin(), ms.end());
  double sum = 0;
  for (double v : ms) sum += v;
  s->mean_track_ms = sum / ms.size();
  s->median_track_ms = ms[ms.size() / 2];
  s->p95_track_ms = ms[std::min(ms.size() - 1, static_cast<size_t>(0.95 * ms.size()))];
}

// Mean of ms[begin, end).
std::optional<double> MeanOf(const std::vector<double>& ms, size_t begin,
                             size_t end) {
  if (end <= begin) return std::nullopt;
  double sum = 0;
  for (size_t i = begin; i < end; ++i) sum += ms[i];
  return sum / static_cast<double>(end - begin);
}

// The summary of a finished run from its database (`rows` are its frames).
Summary Summarize(const Database& db, const std::vector<FrameRow>& rows,
                  double wall_s, const StageTimes& stages,
                  const std::vector<GroundTruthPose>* gt) {
  Summary s;
  s.wall_s = wall_s;
  s.stages = stages;
  std::vector<double> track_ms;
  for (const FrameRow& row : rows) {
    s.keyframes += row.is_keyframe;
    if (row.track_ms) track_ms.push_back(*row.track_ms);
  }
  const Estimate est = EstimateFromFrameRows(rows, db.path());
  s.frames = est.tcr->frames;
  s.tracked = est.tcr->tracked;
  s.recovered = est.tcr->recovered;
  s.lost = s.frames - s.tracked - s.recovered;
  s.online_tcr = est.tcr->online_tcr;
  s.overall_tcr = est.tcr->overall_tcr;
  s.maps = static_cast<int64_t>(db.ReadMaps().size());
  for (const MapPointRecord& p : db.ReadMapPoints()) s.map_points += !p.culled;
  const size_t tenth = track_ms.size() / 10;
  if (tenth > 0) {
    s.first10_track_ms = MeanOf(track_ms, 0, tenth);
    s.last10_track_ms = MeanOf(track_ms, track_ms.size() - tenth, track_ms.size());
  }
  TrackTimeStats(track_ms, &s);
  if (gt) {
    const TrajectoryEval r = EvaluateTrajectory(est.poses, *gt, {});
    if (r.ate) s.ate_rmse_m = r.ate->rmse;
    if (r.ate_tracked) s.ate_tracked_rmse_m = r.ate_tracked->rmse;
    if (r.ate_recovered) s.ate_recovered_rmse_m = r.ate_recovered->rmse;
    if (r.rpe) s.rpe_trans_rmse_m = r.rpe->trans_rmse;
    s.scale = r.scale;
  }
  return s;
}

std::string SummaryJson(const Summary& s) {
  JsonWriter w;
  w.BeginObject()
      .Field("frames", s.frames)
      .Field("tracked", s.tracked)
      .Field("recovered", s.recovered)
      .Field("lost", s.lost)
      .Field("online_tcr", s.online_tcr)
      .Field("overall_tcr", s.overall_tcr)
      .Field("maps", s.maps)
      .Field("keyframes", s.keyframes)
      .Field("map_points", s.map_points)
      .Field("mean_track_ms", s.mean_track_ms)
      .Field("median_track_ms", s.median_track_ms)
      .Field("p95_track_ms", s.p95_track_ms)
      .Field("wall_s", s.wall_s)
      .Field("ate_rmse_m", s.ate_rmse_m)
      .Field("rpe_trans_rmse_m", s.rpe_trans_rmse_m)
      .Field("ate_tracked_rmse_m", s.ate_tracked_rmse_m)
      .Field("ate_recovered_rmse_m", s.ate_recovered_rmse_m)
      .Field("first10_track_ms", s.first10_track_ms)
      .Field("last10_track_ms", s.last10_track_ms);
  // Mean per frame of each tracking stage (ms), local mapping per keyframe.
  const StageTimes& t = s.stages;
  const double n = t.frames > 0 ? static_cast<double>(t.frames) : 1.0;
  w.Field("stage_read_ms", t.read_ms / n)
      .Field("stage_extract_ms", t.extract_ms / n)
      .Field("stage_initialize_ms", t.initialize_ms / n)
      .Field("stage_frame_ms", t.frame_ms / n)
      .Field("stage_local_map_ms", t.local_map_ms / n)
      .Field("stage_search_ms", t.search_ms / n)
      .Field("stage_pose_ms", t.pose_ms / n)
      .Field("stage_relocalize_ms", t.relocalize_ms / n)
      .Field("stage_keyframe_ms", t.keyframe_ms / n)
      .Field("mapping_keyframes", t.mapping_keyframes)
      .Field("mapping_ms_per_keyframe",
             t.mapping_keyframes > 0 ? t.mapping_ms / t.mapping_keyframes : 0.0)
      .Field("recovery_runs", t.recovery_runs)
      .Field("recovery_frames", t.recovery_frames)
      .Field("mean_recover_ms",
             t.recovery_frames > 0 ? t.recover_ms / t.recovery_frames : 0.0)
      .Field("max_recover_ms", t.max_recover_ms)
      .Field("recovery_keyframes", t.recovery_keyframes)
      .Field("mean_recover_non_keyframe_ms",
             t.recovered_non_keyframes > 0
                 ? t.recover_non_keyframe_ms / t.recovered_non_keyframes
                 : 0.0)
      .Field("max_recover_non_keyframe_ms", t.max_recover_non_keyframe_ms)
      .Field("local_bas_stopped", static_cast<double>(t.local_bas_stopped))
      .Field("local_ba_ms_per_keyframe",
             t.mapping_keyframes > 0 ? t.local_ba_ms / t.mapping_keyframes : 0.0)
      .EndObject();
  return w.str() + "\n";
}

std::string Fmt(const char* format, std::optional<double> v) {
  if (!v) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, *v);
  return buf;
}

void PrintSummary(const Summary& s) {
  std::printf("frames         %lld (tracked %lld, recovered %lld, lost %lld)\n",
              static_cast<long long>(s.frames), static_cast<long long>(s.tracked),
              static_cast<long long>(s.recovered), static_cast<long long>(s.lost));
  std::printf("TCR            online %s  overall %s\n",
              Fmt("%.1f%%", s.online_tcr ? std::optional<double>(*s.online_tcr * 100) : std::nullopt).c_str(),
              Fmt("%.1f%%", s.overall_tcr ? std::optional<double>(*s.overall_tcr * 100) : std::nullopt).c_str());
  std::printf("map            %lld maps, %lld keyframes, %lld map points\n",
              static_cast<long long>(s.maps), static_cast<long long>(s.keyframes),
              static_cast<long long>(s.map_points));
  std::printf("track time     mean %s  median %s  p95 %s ms\n",
              Fmt("%.1f", s.mean_track_ms).c_str(), Fmt("%.1f", s.median_track_ms).c_str(),
              Fmt("%.1f", s.p95_track_ms).c_str());
  std::printf("track time     first 10%% of frames %s, last 10%% %s ms\n",
              Fmt("%.1f", s.first10_track_ms).c_str(),
              Fmt("%.1f", s.last10_track_ms).c_str());
  const StageTimes& t = s.stages;
  if (t.frames > 0 && t.track_ms > 0) {
    const double n = static_cast<double>(t.frames);
    const auto share = [&](double ms) { return 100.0 * ms / t.track_ms; };
    std::printf(
        "stages         per frame: extract %.1f (%.0f%%), initialize %.1f, "
        "motion/ref kf %.1f, local map %.1f + search %.1f + pose %.1f, "
        "relocalize %.1f, keyframe %.1f ms; image decoding %.1f ms (not in "
        "track time)\n",
        t.extract_ms / n, share(t.extract_ms), t.initialize_ms / n,
        t.frame_ms / n, t.local_map_ms / n, t.search_ms / n, t.pose_ms / n,
        t.relocalize_ms / n, t.keyframe_ms / n, t.read_ms / n);
    const double k = t.mapping_keyframes > 0 ? t.mapping_keyframes : 1.0;
    std::printf(
        "local mapping  %lld proposals, %.1f s; per keyframe (%lld): insert "
        "%.1f, point culling %.1f, triangulation %.1f, fusion %.1f, local BA "
        "%.1f, keyframe culling %.1f, snapshot %.1f ms\n",
        static_cast<long long>(t.mapping_jobs), t.mapping_ms / 1000,
        static_cast<long long>(t.mapping_keyframes), t.insert_ms / k,
        t.point_culling_ms / k, t.creation_ms / k, t.fusion_ms / k,
        t.local_ba_ms / k, t.keyframe_culling_ms / k, t.snapshot_ms / k);
    if (t.local_bas > 0) {
      const double b = static_cast<double>(t.local_bas);
      std::printf(
          "local BA       %lld runs, mean %.0f free + %.0f fixed keyframes, "
          "%.0f points, %.0f observations; %lld stopped early for the "
          "tracker\n",
          static_cast<long long>(t.local_bas), t.ba_free_keyframes / b,
          t.ba_fixed_keyframes / b, t.ba_points / b, t.ba_observations / b,
          static_cast<long long>(t.local_bas_stopped));
    }
  }
  if (t.recovery_runs > 0) {
    const auto per = [](double ms, int64_t n) { return n > 0 ? ms / n : 0.0; };
    std::printf(
        "recovery       %lld runs, %lld of %lld frames recovered, %lld made "
        "keyframes; non-keyframe %.2f ms mean, %.2f ms max; keyframe "
        "registration + local mapping %.1f ms mean\n",
        static_cast<long long>(t.recovery_runs),
        static_cast<long long>(t.recovered_frames),
        static_cast<long long>(t.recovery_frames),
        static_cast<long long>(t.recovery_keyframes),
        per(t.recover_non_keyframe_ms, t.recovered_non_keyframes),
        t.max_recover_non_keyframe_ms,
        per(t.recover_keyframe_ms, t.recovery_keyframes) +
            per(t.recovery_keyframe_ms, t.recovery_keyframes));
  }
  std::printf("wall time      %.1f s\n", s.wall_s);
  if (s.scale || s.ate_rmse_m) {
    std::printf("ATE            rmse %s m (Sim(3) per map); tracked frames %s, recovered frames %s\n",
                Fmt("%.4f", s.ate_rmse_m).c_str(), Fmt("%.4f", s.ate_tracked_rmse_m).c_str(),
                Fmt("%.4f", s.ate_recovered_rmse_m).c_str());
    std::printf("RPE            trans rmse %s m (delta 1 s)\n",
                Fmt("%.4f", s.rpe_trans_rmse_m).c_str());
  }
}

// Frames per second: from the median timestamp step (a dataset of one frame
// counts as 30 fps).
double FrameRate(const Dataset& dataset) {
  std::vector<double> steps;
  for (size_t i = 1; i < dataset.frames.size(); ++i) {
    steps.push_back(dataset.frames[i].timestamp - dataset.frames[i - 1].timestamp);
  }
  if (steps.empty()) return 30;
  std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
  const double step = steps[steps.size() / 2];
  return step > 0 ? 1.0 / step : 30;
}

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

}  // namespace

int RunSlamdbRun(int argc, char** argv) {
  return RunTool(kProgram, [&]() {
    ArgParser args(kProgram,
                   "--dataset DIR --db OUT.db [--camera FILE] [--config FILE] "
                   "[--trajectory OUT.txt] [--gt FILE] [--summary-json FILE] "
                   "[--sequential] [--realtime] [--no-recovery] "
                   "[--recovery-policy N|unlimited] [--overwrite]");
    args.AddOption("dataset", "image sequence (rgb.txt, EuRoC, KITTI or a folder)");
    args.AddOption("camera", "camera file (default: the dataset's own)");
    args.AddOption("config", "parameters (YAML, see config/slamdb.yaml)");
    args.AddOption("db", "output database (must not exist unless --overwrite)");
    args.AddOption("trajectory", "write a TUM trajectory of every posed frame");
    args.AddOption("gt", "ground truth (TUM) for ATE/RPE in the summary");
    args.AddOption("summary-json", "write the summary as JSON");
    args.AddOption("fps", "frame rate of a plain image folder");
    args.AddOption("max-frames", "process only the first N frames");
    args.AddFlag("sequential", "run every stage in one thread, deterministically");
    args.AddFlag("realtime", "feed frames at their timestamps");
    args.AddFlag("no-recovery", "do not run the recovery worker");
    args.AddOption("recovery-policy",
                   "recovered keyframes allowed per live frame (threaded mode; "
                   "default 1), or 'unlimited': tracking waits for recovery");
    args.AddFlag("overwrite", "replace existing outputs");
    if (!args.ParseOrPrintHelp(argc, argv)) return 0;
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
    SlamdbConfig config;
    if (auto path = args.GetOptional("config")) config = LoadConfig(*path);
    DatasetOptions dataset_options;
    if (args.Has("fps")) {
      dataset_options.fps = args.GetDouble("fps", 0);
      if (!(*dataset_options.fps > 0)) throw UsageError("--fps must be > 0");
    }
    const Dataset dataset = OpenDataset(args.Get("dataset"), dataset_options);
    std::string camera_source;
    Camera camera;
    if (auto path = args.GetOptional("camera")) {
      camera = LoadCameraFile(*path).camera;
      camera_source = *path;
    } else if (dataset.camera) {
      camera = dataset.camera->camera;
      camera_source = dataset.camera_path;
    } else {
      throw InputError(dataset.root +
                       ": no camera file in the dataset; pass --camera FILE");
    }
    {
      cv::Mat first;
      std::string error;
      if (ReadGreyImage(dataset.ImagePath(0), &first, &error) &&
          (first.cols != camera.width || first.rows != camera.height)) {
        throw InputError(dataset.ImagePath(0) + ": image is " +
                         std::to_string(first.cols) + "x" + std::to_string(first.rows) +
                         " but camera " + camera_source + " is " +
                         std::to_string(camera.width) + "x" + std::to_string(camera.height));
      }
    }
    if (config.tracking.keyframes.max_frames == 0) {
      config.tracking.keyframes.max_frames =
          static_cast<int>(std::lround(FrameRate(dataset)));
    }
    std::optional<std::vector<GroundTruthPose>> gt;
    if (auto path = args.GetOptional("gt")) gt = ReadGroundTruth(*path);
    const int max_frames = args.GetInt("max-frames", 0);
    if (max_frames < 0) throw UsageError("--max-frames must be >= 0");
    const bool overwrite = args.Has("overwrite");

    ScopedOutput db_out(args.Get("db"), ScopedOutput::Kind::kFile, overwrite);
    std::optional<ScopedOutput> trajectory_out, keyframes_out, json_out;
    if (auto path = args.GetOptional("trajectory")) {
      trajectory_out.emplace(*path, ScopedOutput::Kind::kFile, overwrite);
      keyframes_out.emplace(KeyframePath(*path), ScopedOutput::Kind::kFile, overwrite);
    }
    if (auto path = args.GetOptional("summary-json")) {
      json_out.emplace(*path, ScopedOutput::Kind::kFile, overwrite);
    }

    const Timer wall;
    StageTimes stages;
    {
      Database db(db_out.temp_path(), Database::Mode::kCreate);
      RunInfo run;
      run.program_version = SLAMDB_VERSION;
      run.dataset_path = dataset.root;
      run.command_line = args.command_line();
      run.config_yaml = ConfigToYaml(config);
      db.WriteRun(run);
      const camera_t camera_id = db.WriteCamera(camera);
      SlamSystemOptions options;
      options.sequential = args.Has("sequential");
      options.recovery = !args.Has("no-recovery");
      options.recovery_keyframes_per_frame = recovery_keyframes_per_frame;
      SlamSystem slam(config, camera, camera_id, options, &db);
      const size_t n = max_frames > 0
                           ? std::min<size_t>(max_frames, dataset.frames.size())
                           : dataset.frames.size();
      const auto start = std::chrono::steady_clock::now();
      for (size_t i = 0; i < n; ++i) {
        const DatasetFrame& f = dataset.frames[i];
        if (args.Has("realtime")) {
          // Feed each frame no earlier than its timestamp (ORB-SLAM3's
          // examples sleep the rest of the frame period).
          const auto due = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                       std::chrono::duration<double>(f.timestamp -
                                                                     dataset.frames[0].timestamp));
          std::this_thread::sleep_until(due);
        }
        slam.ProcessFrame(static_cast<frame_t>(i), f.timestamp, f.image_path,
                          dataset.ImagePath(i));
      }
      slam.Finish();
      stages = slam.Times();
      db.FinishWriting();
    }
    const double wall_s = wall.ElapsedSeconds();
    Summary summary;
    {
      const Database db(db_out.temp_path(), Database::Mode::kReadOnly);
      const std::vector<FrameRow> rows = db.ReadFrames();
      summary = Summarize(db, rows, wall_s, stages, gt ? &*gt : nullptr);
      if (trajectory_out) {
        WriteTrajectories(rows, trajectory_out->temp_path(),
                          keyframes_out->temp_path());
      }
    }
    if (json_out) {
      WriteFileAtomically(json_out->temp_path(), SummaryJson(summary));
    }
    db_out.Commit();
    if (trajectory_out) {
      trajectory_out->Commit();
      keyframes_out->Commit();
    }
    if (json_out) json_out->Commit();
    PrintSummary(summary);
    return 0;
  });
}

}  // namespace slamdb
