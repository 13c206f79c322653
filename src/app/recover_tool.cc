#include "app/recover_tool.h"

#include <cstdio>
#include <algorithm>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include "app/cli.h"
#include "app/config.h"
#include "app/estimate_io.h"
#include "app/map_loader.h"
#include "app/walk_triangulator.h"
#include "db/database.h"
#include "eval/trajectory_eval.h"
#include "features/orb_extractor.h"
#include "mapping/local_mapper.h"
#include "recovery/recovery_worker.h"
#include "util/check.h"
#include "util/json.h"
#include "util/output_path.h"
#include "util/timer.h"

namespace slamdb {
namespace {

constexpr char kProgram[] = "slamdb_recover";

struct RecoveryStats {
  int frames = 0, recovered = 0, keyframes = 0;
  double recover_ms = 0, max_recover_ms = 0, read_ms = 0;
  // Neighbour search, PnP, PnP refinement, local search, final refinement,
  // walk-point triangulation.
  double steps_ms[6] = {0, 0, 0, 0, 0, 0};
  int walk_points = 0;
};

// Writes each outcome straight into the output database; a keyframe from
// recovery (recovery.insert_keyframes) goes through `mapper`, the maps'
// owner, and its map change is written too.
class DatabaseSink : public RecoverySink {
 public:
  DatabaseSink(Database* db, LocalMapper* mapper, RecoveryStats* stats)
      : db_(db), mapper_(mapper), stats_(stats) {}

  void FrameDone(const RecoveryTrigger& trigger,
                 const FrameRecovery& f) override {
    ++stats_->frames;
    stats_->recovered += f.recovered;
    WriteFrameRecovery(f, trigger.map_id, db_);
    stats_->recover_ms += f.recover_ms;
    stats_->read_ms += f.read_ms;
    stats_->steps_ms[0] += f.neighbor_search_ms;
    stats_->steps_ms[1] += f.pnp_ms;
    stats_->steps_ms[2] += f.pnp_refine_ms;
    stats_->steps_ms[3] += f.local_search_ms;
    stats_->steps_ms[4] += f.final_refine_ms;
    stats_->steps_ms[5] += f.triangulate_ms;
    stats_->walk_points += f.num_walk_points;
    stats_->max_recover_ms = std::max(stats_->max_recover_ms, f.recover_ms);
  }

  MapSnapshot AddKeyframe(const RecoveryTrigger& trigger, Keyframe keyframe) override {
    ++stats_->keyframes;
    WriteMapDelta(mapper_->Process(KeyframeProposal{trigger.map_id, std::move(keyframe)}), db_);
    return std::make_shared<const Map>(mapper_->map(trigger.map_id));
  }

 private:
  Database* const db_;
  LocalMapper* const mapper_;
  RecoveryStats* const stats_;
};

}  // namespace

int RunSlamdbRecover(int argc, char** argv) {
  return RunTool(kProgram, [&]() {
    ArgParser args(kProgram,
                   "Re-runs the recovery worker on a finished run from its rows alone (no "
                   "dataset, no image decoding, no feature extraction): OUT.db is a copy of "
                   "IN.db in which the lost and unrecoverable frames before every init, reinit "
                   "and relocalization event are registered against the map as the run left it. "
                   "For tuning the recovery keys of config/slamdb.yaml without rerunning the "
                   "SLAM.");
    args.AddOption("db", "database of a finished slamdb_run (not changed)");
    args.AddOption("out", "output database: IN.db with recovery re-run");
    args.AddOption("config", "recovery parameters (YAML, see config/slamdb.yaml); its recovery "
                   "section replaces the run's");
    args.AddOption("gt", "ground truth (TUM) for the ATE of the result");
    args.AddOption("summary-json", "write the summary as JSON");
    args.AddFlag("overwrite", "replace existing outputs");
    args.Required("db");
    args.Required("out");
    if (!args.ParseOrPrintHelp(argc, argv)) return 0;
    const bool overwrite = args.Has("overwrite");

    // Check every input before creating any output.
    const Database in(args.Get("db"), Database::Mode::kReadOnly);
    const std::optional<RunInfo> run = in.ReadRun();
    if (!run) throw InputError(in.path() + ": no run row");
    SlamdbConfig config;
    ApplyConfigYaml(run->config_yaml, in.path() + " (runs.config_yaml)", &config);
    if (auto path = args.GetOptional("config")) {
      const SlamdbConfig user = LoadConfig(*path);
      config.recovery = user.recovery;
    }
    config.recovery.retry_unrecoverable = true;
    const auto cameras = in.ReadCameras();
    if (cameras.empty()) throw InputError(in.path() + ": no camera row");
    std::optional<std::vector<GroundTruthPose>> gt;
    if (auto path = args.GetOptional("gt")) gt = ReadGroundTruth(*path);
    const Completeness before = in.ReadCompleteness();

    ScopedOutput out_file(args.Get("out"), ScopedOutput::Kind::kFile, overwrite);
    std::optional<ScopedOutput> json_out;
    if (auto path = args.GetOptional("summary-json")) {
      json_out.emplace(*path, ScopedOutput::Kind::kFile, overwrite);
    }
    in.CopyTo(out_file.temp_path());

    const Timer wall;
    const std::vector<double> scales = PyramidScaleFactors(
        config.features.num_levels, config.features.scale_factor);
    const RecoveryWorker worker(
        RecoveryOptionsOf(config), cameras.front().second, scales,
        MakeWalkTriangulator(cameras.front().second, scales, config.mapping));
    // Local mapping for the keyframes from recovery, with ids after the
    // database's.
    IdSource ids;
    {
      point3d_t next_point = 0;
      map_t next_map = 0;
      for (const MapPointRecord& p : in.ReadMapPoints()) {
        next_point = std::max<point3d_t>(next_point, p.point_id + 1);
      }
      for (const MapRecord& m : in.ReadMaps()) next_map = std::max<map_t>(next_map, m.map_id + 1);
      ids.Reserve(next_point, next_map);
    }
    LocalMapper mapper(config.mapping, cameras.front().second, scales, &ids);
    int runs = 0;
    RecoveryStats stats;
    Completeness after;
    std::optional<TrajectoryEval> eval;
    {
      Database out(out_file.temp_path(), Database::Mode::kReadWrite);
      DatabaseSink sink(&out, &mapper, &stats);
      std::set<map_t> loaded;
      for (const EventRecord& e : out.ReadEvents()) {
        if (e.type != EventType::kInit && e.type != EventType::kReinit &&
            e.type != EventType::kRelocalization) {
          continue;
        }
        if (e.map_id == kInvalidMapId || e.frame_id == kInvalidFrameId) continue;
        if (!loaded.count(e.map_id)) {
          Map rows = LoadMap(out, e.map_id, scales);
          if (rows.NumKeyframes() == 0) continue;
          // The map owner takes the map as the rows hold it (nothing to
          // write: its delta is dropped).
          mapper.Process(InitialMapProposal{std::move(rows), MapReason::kResume});
          loaded.insert(e.map_id);
        }
        // As it is now: keyframes from earlier triggers included.
        const MapSnapshot map = std::make_shared<const Map>(mapper.map(e.map_id));
        RecoveryTrigger t;
        t.cause = e.type;
        t.frame_id = e.frame_id;
        t.map_id = e.map_id;
        if (e.type != EventType::kRelocalization) {
          // The map's first keyframe is the initializer's reference frame.
          const std::vector<frame_t> kfs = map->KeyframeIds();
          if (!kfs.empty() && kfs.front() < e.frame_id) t.reference_frame_id = kfs.front();
        }
        const std::optional<FrameRow> trigger_row = out.ReadFrameRow(e.frame_id);
        if (!trigger_row || !trigger_row->cam_from_world ||
            trigger_row->map_id != e.map_id) {
          continue;  // The trigger frame lost its pose later (or never had one).
        }
        Database::Transaction txn(&out);
        out.WriteEvent({EventType::kRecoveryStart, t.frame_id, t.map_id,
                        std::string("slamdb_recover: untracked frames before frame ") +
                            std::to_string(t.frame_id) + " (" + ToString(t.cause) + ")"});
        const RecoveryReport report = worker.Recover(t, map, out, &sink);
        out.WriteEvent({EventType::kRecoveryEnd, t.frame_id, t.map_id,
                        "slamdb_recover: " + report.Summary()});
        txn.Commit();
        ++runs;
      }
      after = out.ReadCompleteness();
      if (gt) {
        const Estimate est = EstimateFromFrameRows(out.ReadFrames(), out.path());
        eval = EvaluateTrajectory(est.poses, *gt, {});
      }
      out.FinishWriting();
    }
    const double wall_s = wall.ElapsedSeconds();

    const auto pct = [](const std::optional<double>& v) {
      char buf[32];
      if (!v) return std::string("n/a");
      std::snprintf(buf, sizeof(buf), "%.1f%%", *v * 100);
      return std::string(buf);
    };
    if (json_out) {
      JsonWriter w;
      w.BeginObject()
          .Field("frames", after.frames)
          .Field("tracked", after.tracked)
          .Field("recovered", after.recovered)
          .Field("lost", after.untracked)
          .Field("online_tcr", after.online_tcr)
          .Field("overall_tcr_before", before.overall_tcr)
          .Field("overall_tcr", after.overall_tcr)
          .Field("recovery_runs", runs)
          .Field("recovery_frames", stats.frames)
          .Field("recovered_frames", stats.recovered)
          .Field("recovery_keyframes", stats.keyframes)
          .Field("mean_recover_ms", stats.frames > 0
                                        ? stats.recover_ms / stats.frames
                                        : 0.0)
          .Field("max_recover_ms", stats.max_recover_ms)
          .Field("ate_rmse_m", eval && eval->ate ? std::optional<double>(eval->ate->rmse)
                                                 : std::nullopt)
          .Field("ate_recovered_rmse_m",
                 eval && eval->ate_recovered
                     ? std::optional<double>(eval->ate_recovered->rmse)
                     : std::nullopt)
          .Field("wall_s", wall_s)
          .EndObject();
      WriteFileAtomically(json_out->temp_path(), w.str() + "\n");
    }
    out_file.Commit();
    if (json_out) json_out->Commit();
    std::printf("frames         %lld (tracked %lld, recovered %lld, untracked %lld)\n",
                static_cast<long long>(after.frames), static_cast<long long>(after.tracked),
                static_cast<long long>(after.recovered),
                static_cast<long long>(after.untracked));
    std::printf("TCR            online %s  overall %s (was %s)\n", pct(after.online_tcr).c_str(),
                pct(after.overall_tcr).c_str(), pct(before.overall_tcr).c_str());
    const double n = stats.frames > 0 ? stats.frames : 1;
    std::printf("recovery       %d runs, %d of %d frames recovered, %d made keyframes; per "
                "frame mean %.2f ms (reading the row %.2f ms), max %.2f ms\n",
                runs, stats.recovered, stats.frames, stats.keyframes,
                stats.recover_ms / n, stats.read_ms / n,
                stats.max_recover_ms);
    std::printf("per frame      neighbour search %.2f, PnP %.2f + refine %.2f, local search "
                "%.2f, final refine %.2f, walk points %.2f ms (%d points)\n",
                stats.steps_ms[0] / n, stats.steps_ms[1] / n,
                stats.steps_ms[2] / n, stats.steps_ms[3] / n,
                stats.steps_ms[4] / n, stats.steps_ms[5] / n, stats.walk_points);
    if (eval && eval->ate) {
      std::printf("ATE            rmse %.4f m; recovered frames %s\n", eval->ate->rmse,
                  eval->ate_recovered
                      ? (std::to_string(eval->ate_recovered->rmse) + " m").c_str()
                      : "n/a");
    }
    std::printf("wall time      %.2f s\n", wall_s);
    return 0;
  });
}

}  // namespace slamdb
