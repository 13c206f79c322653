#include "app/run_summary.h"

#include <algorithm>
#include <cstdio>

#include "app/estimate_io.h"
#include "util/json.h"
#include "util/output_path.h"

namespace slamdb {

namespace {

// Mean, median and 95th percentile of the track times.
void TrackTimeStats(std::vector<double> ms, RunSummary* s) {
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

// Mean recover time of a recovered non-keyframe, and of a recovery keyframe
// (its registration and its local mapping); 0 when there is none.
double MeanRecoverNonKeyframeMs(const StageTimes& t) {
  return t.recovered_non_keyframes > 0
             ? t.recover_non_keyframe_ms / t.recovered_non_keyframes
             : 0.0;
}
double MeanRecoverKeyframeMs(const StageTimes& t) {
  return t.recovery_keyframes > 0
             ? (t.recover_keyframe_ms + t.recovery_keyframe_ms) / t.recovery_keyframes
             : 0.0;
}

// `bytes` / `s.frames`; nullopt without either.
std::optional<double> PerFrameBytes(std::optional<int64_t> bytes, const RunSummary& s) {
  if (!bytes || s.frames <= 0) return std::nullopt;
  return static_cast<double>(*bytes) / static_cast<double>(s.frames);
}

// Storage writes over the database's size (how many times over each byte of
// the file was written: WAL, checkpoints, rewritten pages).
std::optional<double> WriteAmplification(const RunSummary& s) {
  if (!s.write_bytes || !s.db_bytes || *s.db_bytes <= 0) return std::nullopt;
  return static_cast<double>(*s.write_bytes) / static_cast<double>(*s.db_bytes);
}

// "850 B", "65.5 KB", "48.2 MB", "412 MB", "1.25 GB" (decimal units);
// "n/a" when absent.
std::string FormatBytes(std::optional<double> bytes) {
  if (!bytes) return "n/a";
  const double b = *bytes;
  char buf[32];
  if (b < 1e3) {
    std::snprintf(buf, sizeof(buf), "%.0f B", b);
  } else if (b < 1e6) {
    std::snprintf(buf, sizeof(buf), "%.1f KB", b / 1e3);
  } else if (b < 1e8) {
    std::snprintf(buf, sizeof(buf), "%.1f MB", b / 1e6);
  } else if (b < 1e9) {
    std::snprintf(buf, sizeof(buf), "%.0f MB", b / 1e6);
  } else {
    std::snprintf(buf, sizeof(buf), "%.2f GB", b / 1e9);
  }
  return buf;
}

std::optional<double> AsDouble(std::optional<int64_t> v) {
  if (!v) return std::nullopt;
  return static_cast<double>(*v);
}

// The summary's memory/disk line.
void PrintResources(const RunSummary& s) {
  std::printf("memory/disk    peak RSS %s; database %s (%s per frame); written %s (%s per "
              "frame, %s the file)\n",
              FormatBytes(AsDouble(s.peak_rss_bytes)).c_str(),
              FormatBytes(AsDouble(s.db_bytes)).c_str(),
              FormatBytes(PerFrameBytes(s.db_bytes, s)).c_str(),
              FormatBytes(AsDouble(s.write_bytes)).c_str(),
              FormatBytes(PerFrameBytes(s.write_bytes, s)).c_str(),
              FormatOptional("%.1fx", WriteAmplification(s)).c_str());
}

}  // namespace

void MeasureRunResources(const std::string& db_path, const ProcessIo* io_at_start,
                         RunSummary* s) {
  if (const std::optional<ProcessMemory> m = ReadProcessMemory()) {
    s->peak_rss_bytes = m->peak_rss_bytes;
  }
  s->db_bytes = DatabaseFileBytes(db_path);
  if (const std::optional<ProcessIo> io = ReadProcessIo()) {
    s->write_bytes = io->write_bytes - (io_at_start ? io_at_start->write_bytes : 0);
  }
}

RunSummary SummarizeRun(const Database& db, const std::vector<FrameRow>& rows,
                  double wall_s, const StageTimes& stages,
                  const std::vector<GroundTruthPose>* gt) {
  RunSummary s;
  s.wall_s = wall_s;
  s.stages = stages;
  const auto cameras = db.ReadCameras();
  if (!cameras.empty()) s.camera = cameras.front().second;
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
  s.merges = static_cast<int64_t>(db.ReadMapMerges().size());
  s.maps_at_end = static_cast<int64_t>(db.ReadMapsAtEnd().size());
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
    s.consistency = r.consistency;
  }
  return s;
}

std::string RunSummaryJson(const RunSummary& s) {
  JsonWriter w;
  w.BeginObject();
  WriteRunSummaryFields(s, &w);
  w.EndObject();
  return w.str() + "\n";
}

void WriteRunSummaryFields(const RunSummary& s, JsonWriter* json) {
  JsonWriter& w = *json;
  w.Field("frames", s.frames)
      .Field("tracked", s.tracked)
      .Field("recovered", s.recovered)
      .Field("lost", s.lost)
      .Field("online_tcr", s.online_tcr)
      .Field("overall_tcr", s.overall_tcr)
      .Field("maps", s.maps)
      .Field("maps_at_end", s.maps_at_end)
      .Field("merges", s.merges)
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
      .Field("last10_track_ms", s.last10_track_ms)
      .Field("peak_rss_bytes", s.peak_rss_bytes)
      .Field("db_bytes", s.db_bytes)
      .Field("db_bytes_per_frame", PerFrameBytes(s.db_bytes, s))
      .Field("write_bytes", s.write_bytes)
      .Field("write_bytes_per_frame", PerFrameBytes(s.write_bytes, s))
      .Field("write_amplification", WriteAmplification(s));
  if (s.camera) {
    // Flat, as every other field (readers take the summary as one mapping).
    const Camera& c = *s.camera;
    w.Field("camera_origin", s.camera_origin)
        .Field("camera_model", c.ModelName())
        .Field("camera_width", c.width)
        .Field("camera_height", c.height)
        .Field("camera_fx", c.fx)
        .Field("camera_fy", c.fy)
        .Field("camera_cx", c.cx)
        .Field("camera_cy", c.cy)
        .Field("camera_k1", c.k1)
        .Field("camera_k2", c.k2)
        .Field("camera_p1", c.p1)
        .Field("camera_p2", c.p2)
        .Field("camera_k3", c.k3)
        .Field("camera_k4", c.k4);
  }
  WriteConsistencyFields(s.consistency.value_or(ScaleConsistency{}), {}, false, &w);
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
      .Field("stage_db_write_ms", t.db_write_ms / n)
      .Field("mapping_wait_s", t.mapping_wait_ms / 1000)
      .Field("mapping_keyframes", t.mapping_keyframes)
      .Field("mapping_ms_per_keyframe",
             t.mapping_keyframes > 0 ? t.mapping_ms / t.mapping_keyframes : 0.0)
      .Field("recovery_runs", t.recovery_runs)
      .Field("recovery_frames", t.recovery_frames)
      .Field("mean_recover_ms",
             t.recovery_frames > 0 ? t.recover_ms / t.recovery_frames : 0.0)
      .Field("max_recover_ms", t.max_recover_ms)
      .Field("recovery_keyframes", t.recovery_keyframes)
      .Field("mean_recover_non_keyframe_ms", MeanRecoverNonKeyframeMs(t))
      .Field("max_recover_non_keyframe_ms", t.max_recover_non_keyframe_ms)
      .Field("mean_recover_keyframe_ms", MeanRecoverKeyframeMs(t))
      .Field("max_recover_keyframe_ms", t.max_recover_keyframe_ms)
      .Field("local_bas_stopped", static_cast<double>(t.local_bas_stopped))
      .Field("loops_detected", t.loops_detected)
      .Field("loops_corrected", t.loops_corrected)
      .Field("global_bas", t.global_bas)
      .Field("global_ba_ms", t.global_ba_ms)
      .Field("loop_detection_ms_per_keyframe",
             t.mapping_keyframes > 0 ? t.loop_detection_ms / t.mapping_keyframes : 0.0)
      .Field("local_ba_ms_per_keyframe",
             t.mapping_keyframes > 0 ? t.local_ba_ms / t.mapping_keyframes : 0.0);
}

void PrintRunSummary(const RunSummary& s) {
  if (s.camera) {
    const Camera& c = *s.camera;
    std::printf("camera         %s: %dx%d, fx %.2f fy %.2f cx %.2f cy %.2f", s.camera_origin.c_str(),
                c.width, c.height, c.fx, c.fy, c.cx, c.cy);
    if (c.IsFisheye()) {
      std::printf(", Kannala-Brandt k1 %.5f k2 %.5f k3 %.5f k4 %.5f", c.k1, c.k2, c.k3, c.k4);
    } else if (c.HasDistortion()) {
      std::printf(", k1 %.4f k2 %.4f p1 %.4f p2 %.4f k3 %.4f", c.k1, c.k2, c.p1, c.p2, c.k3);
    }
    std::printf("\n");
  }
  std::printf("frames         %lld (tracked %lld, recovered %lld, lost %lld)\n",
              static_cast<long long>(s.frames), static_cast<long long>(s.tracked),
              static_cast<long long>(s.recovered), static_cast<long long>(s.lost));
  std::printf("TCR            online %s  overall %s\n",
              FormatOptional("%.1f%%", s.online_tcr ? std::optional<double>(*s.online_tcr * 100) : std::nullopt).c_str(),
              FormatOptional("%.1f%%", s.overall_tcr ? std::optional<double>(*s.overall_tcr * 100) : std::nullopt).c_str());
  std::printf("map            %lld maps at the end (%lld made, %lld merged into another), "
              "%lld keyframes, %lld map points\n",
              static_cast<long long>(s.maps_at_end), static_cast<long long>(s.maps),
              static_cast<long long>(s.merges), static_cast<long long>(s.keyframes),
              static_cast<long long>(s.map_points));
  std::printf("track time     mean %s  median %s  p95 %s ms\n",
              FormatOptional("%.1f", s.mean_track_ms).c_str(), FormatOptional("%.1f", s.median_track_ms).c_str(),
              FormatOptional("%.1f", s.p95_track_ms).c_str());
  std::printf("track time     first 10%% of frames %s, last 10%% %s ms\n",
              FormatOptional("%.1f", s.first10_track_ms).c_str(),
              FormatOptional("%.1f", s.last10_track_ms).c_str());
  const StageTimes& t = s.stages;
  if (t.frames > 0 && t.track_ms > 0) {
    const double n = static_cast<double>(t.frames);
    const auto share = [&](double ms) { return 100.0 * ms / t.track_ms; };
    std::printf(
        "stages         per frame: extract %.1f (%.0f%%), initialize %.1f, "
        "motion/ref kf %.1f, local map %.1f + search %.1f + pose %.1f, "
        "relocalize %.1f, keyframe %.1f ms; image decoding %.1f ms, database "
        "writer %.1f ms (not in track time)\n",
        t.extract_ms / n, share(t.extract_ms), t.initialize_ms / n,
        t.frame_ms / n, t.local_map_ms / n, t.search_ms / n, t.pose_ms / n,
        t.relocalize_ms / n, t.keyframe_ms / n, t.read_ms / n,
        t.db_write_ms / n);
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
    std::printf("loops          %lld detected (events of type loop), %lld corrected, %lld "
                "maps merged, %lld global BAs (%.0f ms); place recognition, corrections "
                "and merges %.2f ms per keyframe\n",
                static_cast<long long>(t.loops_detected),
                static_cast<long long>(t.loops_corrected), static_cast<long long>(t.merges),
                static_cast<long long>(t.global_bas), t.global_ba_ms,
                t.loop_detection_ms / k);
    if (t.mapping_waits > 0) {
      std::printf(
          "mapping wait   %.1f s in %lld waits: the tracker waited for a keyframe's new "
          "points before the next frame (not in track time)\n",
          t.mapping_wait_ms / 1000, static_cast<long long>(t.mapping_waits));
    }
  }
  if (t.recovery_runs > 0) {
    std::printf(
        "recovery       %lld runs, %lld of %lld frames recovered, %lld made "
        "keyframes; non-keyframe %.2f ms mean, %.2f ms max; keyframe "
        "registration + local mapping %.1f ms mean, %.1f ms max\n",
        static_cast<long long>(t.recovery_runs),
        static_cast<long long>(t.recovered_frames),
        static_cast<long long>(t.recovery_frames),
        static_cast<long long>(t.recovery_keyframes),
        MeanRecoverNonKeyframeMs(t), t.max_recover_non_keyframe_ms,
        MeanRecoverKeyframeMs(t), t.max_recover_keyframe_ms);
  }
  std::printf("wall time      %.1f s\n", s.wall_s);
  PrintResources(s);
  if (s.scale || s.ate_rmse_m) {
    std::printf("ATE            rmse %s m (Sim(3) per map); tracked frames %s, recovered frames %s\n",
                FormatOptional("%.4f", s.ate_rmse_m).c_str(), FormatOptional("%.4f", s.ate_tracked_rmse_m).c_str(),
                FormatOptional("%.4f", s.ate_recovered_rmse_m).c_str());
    std::printf("RPE            trans rmse %s m (delta 1 s)\n",
                FormatOptional("%.4f", s.rpe_trans_rmse_m).c_str());
    if (s.consistency) std::printf("%s", ConsistencyText(*s.consistency, {}).c_str());
  }
}

}  // namespace slamdb
