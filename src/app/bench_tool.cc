#include "app/bench_tool.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <vector>

#include "app/bench_baseline.h"
#include "app/cli.h"
#include "app/config.h"
#include "app/estimate_io.h"
#include "app/run_sequence.h"
#include "app/run_summary.h"
#include "db/database.h"
#include "io/dataset.h"
#include "synth/perturb.h"
#include "util/check.h"
#include "util/json.h"
#include "util/log.h"
#include "util/output_path.h"
#include "util/process_stats.h"
#include "util/string_util.h"
#include "util/timer.h"

#ifndef SLAMDB_VERSION
#define SLAMDB_VERSION "unknown"
#endif

namespace slamdb {

namespace {

namespace fs = std::filesystem;

constexpr char kProgram[] = "slamdb_bench";

enum class BenchMode { kSequential, kThreaded, kRealtime };

const char* ToString(BenchMode m) {
  switch (m) {
    case BenchMode::kSequential: return "sequential";
    case BenchMode::kThreaded: return "threaded";
    case BenchMode::kRealtime: return "realtime";
  }
  return "?";
}

// One sequence of the bench: a dataset folder as it is, or a perturbed copy.
struct BenchSequence {
  std::string name;  // "vamr_desk" or "vamr_desk+rotation"
  std::string dir;
  std::string groundtruth;  // Empty: no ATE.
};

struct BenchRun {
  std::string sequence;
  bool recovery = false;
  RunSummary summary;
  std::optional<BenchCost> baseline;  // --baseline-bin's run of the same.
};

std::string ReadWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The sequences of --data: every sub-folder that opens as a dataset, by name.
std::vector<std::string> DataSequences(const std::string& data_dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (fs::directory_iterator it(data_dir, ec), end; !ec && it != end;
       it.increment(ec)) {
    if (!it->is_directory()) continue;
    if (!PathExists((it->path() / "rgb.txt").string())) continue;
    names.push_back(it->path().filename().string());
  }
  if (ec) throw InputError(data_dir + ": cannot list the folder: " + ec.message());
  std::sort(names.begin(), names.end());
  return names;
}

std::string GroundTruthOf(const std::string& dir) {
  const std::string gt = dir + "/groundtruth.txt";
  return PathExists(gt) ? gt : std::string();
}

// "SEQ:KIND:FIRST:COUNT[:PARAM]" -> the perturbed variant, made (or reused)
// under work/sequences.
BenchSequence PerturbedSequence(const std::string& arg,
                                const std::string& data_dir,
                                const std::string& work_dir) {
  const size_t colon = arg.find(':');
  if (colon == std::string::npos || colon == 0) {
    throw UsageError("--perturb '" + arg + "': expected SEQ:KIND:FIRST:COUNT[:PARAM]");
  }
  const std::string seq = arg.substr(0, colon);
  const std::string spec_text = arg.substr(colon + 1);
  const PerturbSpec spec = ParsePerturbSpec(spec_text);
  const std::string input = data_dir + "/" + seq;
  if (!IsDirectory(input)) {
    throw InputError("--perturb '" + arg + "': no sequence " + input);
  }
  BenchSequence s;
  s.name = seq + "+" + PerturbKindName(spec.kind);
  s.dir = work_dir + "/sequences/" + s.name;
  // perturbations.json records the specs as given.
  const std::string record = s.dir + "/perturbations.json";
  const bool reuse = IsRegularFile(record) &&
                     ReadWholeFile(record).find("\"" + spec_text + "\"") !=
                         std::string::npos;
  if (!reuse) {
    LogInfo("making " + s.dir + " (" + spec_text + ")");
    PerturbOptions options;
    options.input_dir = input;
    options.output_dir = s.dir;
    options.specs = {spec_text};
    options.overwrite = true;
    options.command_line = "slamdb_bench --perturb " + arg;
    PerturbSequence(options);
  }
  s.groundtruth = GroundTruthOf(s.dir);
  return s;
}

// Runs one sequence into work/NAME.(no_)recovery.db and summarizes it.
BenchRun RunOne(const BenchSequence& seq, bool recovery, BenchMode mode,
                size_t max_frames, const SlamdbConfig& base_config,
                const std::string& work_dir, const std::string& command_line) {
  const Dataset dataset = OpenDataset(seq.dir);
  if (!dataset.camera) {
    throw InputError(dataset.root + ": no camera file in the dataset");
  }
  const Camera camera = dataset.camera->camera;
  SlamdbConfig config = base_config;
  PrepareRun(dataset, camera, dataset.camera_path, &config);
  std::optional<std::vector<GroundTruthPose>> gt;
  if (!seq.groundtruth.empty()) gt = ReadGroundTruth(seq.groundtruth);

  const std::string db_path =
      work_dir + "/" + seq.name + (recovery ? ".recovery.db" : ".no_recovery.db");
  ScopedOutput db_out(db_path, ScopedOutput::Kind::kFile, /*overwrite=*/true);
  RunInfo run;
  run.program_version = SLAMDB_VERSION;
  run.dataset_path = dataset.source;
  run.command_line = command_line;
  run.config_yaml = ConfigToYaml(config);
  SequenceRunOptions options;
  options.system.sequential = mode == BenchMode::kSequential;
  options.system.recovery = recovery;
  options.realtime = mode == BenchMode::kRealtime;
  options.max_frames = max_frames;
  // This run's own peak memory and writes: the runs share the process.
  const bool peak_reset = ResetPeakRss();
  const std::optional<ProcessIo> io_at_start = ReadProcessIo();
  const Timer wall;
  const StageTimes stages =
      RunSequence(dataset, camera, config, run, db_out.temp_path(), options);
  const double wall_s = wall.ElapsedSeconds();
  BenchRun r;
  r.sequence = seq.name;
  r.recovery = recovery;
  {
    const Database db(db_out.temp_path(), Database::Mode::kReadOnly);
    r.summary = SummarizeRun(db, db.ReadFrames(), wall_s, stages,
                             gt ? &*gt : nullptr);
  }
  MeasureRunResources(db_out.temp_path(), io_at_start ? &*io_at_start : nullptr, &r.summary);
  if (!peak_reset) r.summary.peak_rss_bytes.reset();  // Would be an earlier run's.
  if (!io_at_start) r.summary.write_bytes.reset();
  db_out.Commit();
  return r;
}

double PerFrame(double ms, int64_t frames) {
  return frames > 0 ? ms / static_cast<double>(frames) : 0.0;
}

std::string Pct(std::optional<double> v) {
  return FormatOptional("%.3f", v);
}

// `bytes` / `divisor` for the tables (MB, KB per frame); nullopt without bytes.
std::optional<double> Scaled(std::optional<int64_t> bytes, double divisor) {
  if (!bytes || !(divisor > 0)) return std::nullopt;
  return static_cast<double>(*bytes) / divisor;
}

void PrintComparison(const std::vector<BenchRun>& runs) {
  std::printf(
      "\n%-26s %-8s %6s %7s %7s %9s %9s %9s %8s %4s %4s %6s %8s %8s %10s %7s "
      "%8s %6s %7s %8s\n",
      "sequence", "recovery", "frames", "online", "overall", "ate_m", "ate_trk_m",
      "ate_rec_m", "rpe_m", "maps", "kfs", "points", "track_ms", "rec_ms",
      "ate_glob_m", "wscale", "disp1s_m", "short", "rss_MB", "db_KB/fr");
  for (const BenchRun& r : runs) {
    const RunSummary& s = r.summary;
    const StageTimes& t = s.stages;
    std::optional<double> rec_ms;
    if (t.recovered_non_keyframes > 0) {
      rec_ms = t.recover_non_keyframe_ms / t.recovered_non_keyframes;
    }
    // Scale consistency: ATE under one Sim(3), window scale max/min, 1-s
    // displacement error and the share of short 1-s stretches.
    const ScaleConsistency c = s.consistency.value_or(ScaleConsistency{});
    std::printf(
        "%-26s %-8s %6lld %7s %7s %9s %9s %9s %8s %4lld %4lld %6lld %8s %8s %10s "
        "%7s %8s %6s %7s %8s\n",
        r.sequence.c_str(), r.recovery ? "on" : "off",
        static_cast<long long>(s.frames), Pct(s.online_tcr).c_str(),
        Pct(s.overall_tcr).c_str(), FormatOptional("%.4f", s.ate_rmse_m).c_str(),
        FormatOptional("%.4f", s.ate_tracked_rmse_m).c_str(),
        FormatOptional("%.4f", s.ate_recovered_rmse_m).c_str(),
        FormatOptional("%.4f", s.rpe_trans_rmse_m).c_str(),
        static_cast<long long>(s.maps), static_cast<long long>(s.keyframes),
        static_cast<long long>(s.map_points),
        FormatOptional("%.1f", s.mean_track_ms).c_str(),
        FormatOptional("%.2f", rec_ms).c_str(),
        FormatOptional("%.4f", c.ate_rmse).c_str(),
        FormatOptional("%.2f", c.scale_ratio).c_str(),
        FormatOptional("%.4f", c.displacement_rmse).c_str(),
        FormatOptional("%.3f", c.short_stretch_share).c_str(),
        FormatOptional("%.0f", Scaled(s.peak_rss_bytes, 1e6)).c_str(),
        FormatOptional("%.1f", Scaled(s.db_bytes, 1e3 * static_cast<double>(s.frames))).c_str());
  }
}

// Table 1 of the recovery paper: the stages of tracking per frame, of local
// mapping per keyframe, of recovery per recovered frame; then the growth.
void PrintStages(const std::vector<BenchRun>& runs) {
  std::printf(
      "\nper frame (ms): extract, motion model/reference keyframe, local map "
      "tracking (build + search), pose optimization, relocalization, keyframe "
      "decision, database writer (its own thread)\n"
      "per keyframe (ms): triangulation, fusion, local BA, keyframe culling; "
      "recovery: per recovered non-keyframe (ms)\n");
  std::printf("%-26s %-3s %7s %7s %7s %7s %7s %7s %7s | %7s %7s %7s %7s | %7s | %8s %8s\n",
              "sequence", "rec", "extract", "match", "lmap", "pose", "reloc",
              "kf_dec", "db_wr", "triang", "fusion", "loc_ba", "kf_cull",
              "recover", "first10", "last10");
  for (const BenchRun& r : runs) {
    const StageTimes& t = r.summary.stages;
    const int64_t n = t.frames;
    const int64_t k = t.mapping_keyframes;
    std::optional<double> rec;
    if (t.recovered_non_keyframes > 0) {
      rec = t.recover_non_keyframe_ms / t.recovered_non_keyframes;
    }
    std::printf(
        "%-26s %-3s %7.2f %7.2f %7.2f %7.2f %7.2f %7.2f %7.2f | %7.1f %7.1f "
        "%7.1f %7.1f | %7s | %8s %8s\n",
        r.sequence.c_str(), r.recovery ? "on" : "off", PerFrame(t.extract_ms, n),
        PerFrame(t.frame_ms, n), PerFrame(t.local_map_ms + t.search_ms, n),
        PerFrame(t.pose_ms, n), PerFrame(t.relocalize_ms, n),
        PerFrame(t.keyframe_ms, n), PerFrame(t.db_write_ms, n),
        PerFrame(t.creation_ms, k), PerFrame(t.fusion_ms, k),
        PerFrame(t.local_ba_ms, k), PerFrame(t.keyframe_culling_ms, k),
        FormatOptional("%.2f", rec).c_str(),
        FormatOptional("%.1f", r.summary.first10_track_ms).c_str(),
        FormatOptional("%.1f", r.summary.last10_track_ms).c_str());
  }
}

// The cost table: this build's figures and, under them, the baseline build's
// (--baseline-bin) and this build's as a share of the baseline's.
void PrintCosts(const std::vector<BenchRun>& runs) {
  std::printf(
      "\ncost per frame: track time (mean, p95; extraction + tracking), extraction, "
      "database writer (its own thread) and its share of the track time, bytes written "
      "to storage, peak RSS\n");
  std::printf("%-26s %-3s %-9s %6s %7s %7s %8s %7s %8s %8s %7s %7s %9s %7s %7s\n", "sequence", "rec",
              "build", "frames", "online", "overall", "ate_m", "wscale", "track_ms", "p95_ms",
              "extract", "db_wr", "db_wr_pct", "wr_KB", "rss_MB");
  const auto row = [](const std::string& seq, bool rec, const char* build, const BenchCost& c) {
    std::printf("%-26s %-3s %-9s %6lld %7s %7s %8s %7s %8s %8s %7s %7s %9s %7s %7s\n",
                seq.c_str(), rec ? "on" : "off", build, static_cast<long long>(c.frames),
                Pct(c.online_tcr).c_str(), Pct(c.overall_tcr).c_str(),
                FormatOptional("%.4f", c.ate_m).c_str(),
                FormatOptional("%.2f", c.window_scale_ratio).c_str(),
                FormatOptional("%.2f", c.mean_track_ms).c_str(),
                FormatOptional("%.2f", c.p95_track_ms).c_str(),
                FormatOptional("%.2f", c.extract_ms).c_str(),
                FormatOptional("%.2f", c.db_write_ms).c_str(),
                FormatOptional("%.1f%%", c.db_write_share ? std::optional<double>(100 * *c.db_write_share)
                                                          : std::nullopt).c_str(),
                FormatOptional("%.1f", c.write_kb_per_frame).c_str(),
                FormatOptional("%.0f", c.peak_rss_mb).c_str());
  };
  for (const BenchRun& r : runs) {
    const BenchCost c = CostOfSummary(r.summary);
    row(r.sequence, r.recovery, "this", c);
    if (!r.baseline) continue;
    const BenchCost& b = *r.baseline;
    row(r.sequence, r.recovery, "baseline", b);
    std::printf("%-26s %-3s %-9s %6s %7s %7s %8s %7s %8s %8s %7s %7s %9s %7s %7s\n",
                r.sequence.c_str(), r.recovery ? "on" : "off", "this/base", "", "", "", "", "",
                FormatOptional("%.2fx", OptionalRatio(c.mean_track_ms, b.mean_track_ms)).c_str(),
                FormatOptional("%.2fx", OptionalRatio(c.p95_track_ms, b.p95_track_ms)).c_str(),
                FormatOptional("%.2fx", OptionalRatio(c.extract_ms, b.extract_ms)).c_str(),
                FormatOptional("%.2fx", OptionalRatio(c.db_write_ms, b.db_write_ms)).c_str(), "",
                FormatOptional("%.2fx", OptionalRatio(c.write_kb_per_frame, b.write_kb_per_frame)).c_str(),
                FormatOptional("%.2fx", OptionalRatio(c.peak_rss_mb, b.peak_rss_mb)).c_str());
  }
}

void WriteCostFields(const BenchCost& c, JsonWriter* json) {
  json->Field("frames", c.frames)
      .Field("online_tcr", c.online_tcr)
      .Field("overall_tcr", c.overall_tcr)
      .Field("ate_rmse_m", c.ate_m)
      .Field("window_scale_ratio", c.window_scale_ratio)
      .Field("mean_track_ms", c.mean_track_ms)
      .Field("p95_track_ms", c.p95_track_ms)
      .Field("stage_extract_ms", c.extract_ms)
      .Field("stage_db_write_ms", c.db_write_ms)
      .Field("db_write_share", c.db_write_share)
      .Field("write_kb_per_frame", c.write_kb_per_frame)
      .Field("peak_rss_mb", c.peak_rss_mb);
}

std::string BenchJson(const std::vector<BenchRun>& runs, BenchMode mode) {
  JsonWriter w;
  w.BeginObject().Field("mode", ToString(mode)).Key("runs").BeginArray();
  for (const BenchRun& r : runs) {
    const StageTimes& t = r.summary.stages;
    const int64_t k = t.mapping_keyframes;
    w.BeginObject().Field("sequence", r.sequence).Field("recovery", r.recovery);
    WriteRunSummaryFields(r.summary, &w);
    w.Field("mapping_triangulation_ms_per_keyframe", PerFrame(t.creation_ms, k))
        .Field("mapping_fusion_ms_per_keyframe", PerFrame(t.fusion_ms, k))
        .Field("mapping_keyframe_culling_ms_per_keyframe",
               PerFrame(t.keyframe_culling_ms, k));
    if (r.baseline) {
      w.Key("baseline").BeginObject();
      WriteCostFields(*r.baseline, &w);
      w.EndObject();
    }
    w.EndObject();
  }
  w.EndArray().EndObject();
  return w.str() + "\n";
}

// What every run of the bench shares.
struct BenchPlan {
  BenchMode mode = BenchMode::kSequential;
  size_t max_frames = 0;
  SlamdbConfig config;
  std::string config_path;  // Empty: defaults.
  std::optional<std::string> baseline_bin;
  std::string work_dir;
  std::string command_line;
};

BenchMode ParseBenchMode(const std::optional<std::string>& m) {
  if (!m || *m == "sequential") return BenchMode::kSequential;
  if (*m == "threaded") return BenchMode::kThreaded;
  if (*m == "realtime") return BenchMode::kRealtime;
  throw UsageError("--mode must be sequential, threaded or realtime, not '" + *m + "'");
}

// The sequences of --sequences (or all of --data), each opened once so that a
// bad one fails before the first run.
std::vector<BenchSequence> ListSequences(const std::optional<std::string>& list,
                                         const std::string& data_dir) {
  std::vector<std::string> names;
  if (list) {
    names = SplitFields(*list, ",");
    if (names.empty()) throw UsageError("--sequences is empty");
  } else {
    names = DataSequences(data_dir);
    if (names.empty()) throw InputError(data_dir + ": no sequence (no sub-folder with rgb.txt)");
  }
  std::vector<BenchSequence> sequences;
  for (const std::string& name : names) {
    BenchSequence s;
    s.name = name;
    s.dir = data_dir + "/" + name;
    OpenDataset(s.dir);  // Throws InputError naming the problem.
    s.groundtruth = GroundTruthOf(s.dir);
    sequences.push_back(s);
  }
  return sequences;
}

// This build's run of `seq`, then the baseline build's run of the same.
BenchRun RunBoth(const BenchSequence& seq, bool recovery, const BenchPlan& plan) {
  std::fprintf(stderr, "%s: %s, recovery %s ...\n", kProgram, seq.name.c_str(),
               recovery ? "on" : "off");
  BenchRun run = RunOne(seq, recovery, plan.mode, plan.max_frames, plan.config, plan.work_dir,
                        plan.command_line);
  if (!plan.baseline_bin) return run;
  std::fprintf(stderr, "%s: %s, recovery %s, baseline ...\n", kProgram, seq.name.c_str(),
               recovery ? "on" : "off");
  BaselineRunSpec spec;
  spec.bin_dir = *plan.baseline_bin;
  spec.dataset_dir = seq.dir;
  spec.groundtruth = seq.groundtruth;
  spec.config_path = plan.config_path;
  spec.mode = ToString(plan.mode);
  spec.recovery = recovery;
  spec.max_frames = plan.max_frames;
  spec.out_prefix =
      plan.work_dir + "/" + seq.name + (recovery ? ".recovery" : ".no_recovery") + ".baseline";
  run.baseline = RunBaseline(spec);
  return run;
}

void AddBenchOptions(ArgParser* parser) {
  ArgParser& args = *parser;
  args.AddOption("data", "folder of sequences (../shared/data layout)");
  args.AddOption("work", "folder for perturbed sequences and databases");
  args.AddOption("sequences", "comma-separated sub-folders of --data (default: all)");
  args.AddOption("perturb",
                 "add a perturbed variant SEQ+KIND of sequence SEQ, SEQ:KIND:FIRST:COUNT[:PARAM] "
                 "(slamdb_perturb's --spec), made into WORK/sequences and reused while "
                 "its perturbations.json holds the same spec; repeatable");
  args.AddOption("mode", "sequential (default, deterministic), threaded or realtime");
  args.AddOption("config", "parameters (YAML, see config/slamdb.yaml)");
  args.AddOption("json", "also write the results as JSON");
  args.AddOption("max-frames", "run only the first N frames of each sequence");
  args.AddOption("baseline-bin",
                 "folder of another build's tools: after each run, its slamdb_run runs the same "
                 "(WORK/NAME.recovery.baseline.db/.json/.log) and the cost table compares them");
  args.AddOption("log-level", "error, warning (default), info or debug");
  args.Required("data");
  args.Required("work");
}

}  // namespace

int RunSlamdbBench(int argc, char** argv) {
  return RunTool(kProgram, [&]() {
    ArgParser args(kProgram,
                   "Runs every sequence of --data (or those of --sequences) and each perturbed "
                   "variant with and without recovery, and prints the comparison table, the "
                   "per-stage time split of the recovery paper's Table 1 and the cost per frame "
                   "(with --baseline-bin, against another build). Databases: "
                   "WORK/NAME.recovery.db and WORK/NAME.no_recovery.db; perturbed sequences in "
                   "WORK/sequences.");
    AddBenchOptions(&args);
    if (!args.ParseOrPrintHelp(argc, argv)) return 0;
    ApplyLogOptions(kProgram, args);
    BenchPlan plan;
    plan.mode = ParseBenchMode(args.GetOptional("mode"));
    const int max_frames = args.GetInt("max-frames", 0);
    if (max_frames < 0) throw UsageError("--max-frames must be >= 0");
    plan.max_frames = static_cast<size_t>(max_frames);
    const std::string data_dir = args.Get("data");
    plan.work_dir = args.Get("work");
    plan.command_line = args.command_line();
    if (!IsDirectory(data_dir)) throw InputError(data_dir + ": no such folder");
    plan.config_path = args.GetOptional("config").value_or("");
    if (!plan.config_path.empty()) plan.config = LoadConfig(plan.config_path);
    plan.baseline_bin = args.GetOptional("baseline-bin");
    if (plan.baseline_bin) BaselineProgram(*plan.baseline_bin);  // Throws when there is none.

    // Every input is checked before the first run.
    std::vector<BenchSequence> sequences = ListSequences(args.GetOptional("sequences"), data_dir);
    const std::vector<std::string> perturbs = args.GetAll("perturb");
    for (const std::string& p : perturbs) ParsePerturbSpec(p.substr(p.find(':') + 1));
    std::optional<ScopedOutput> json_out;
    if (auto path = args.GetOptional("json")) {
      json_out.emplace(*path, ScopedOutput::Kind::kFile, /*overwrite=*/true);
    }
    std::error_code ec;
    fs::create_directories(plan.work_dir + "/sequences", ec);
    if (ec) throw InputError(plan.work_dir + ": cannot create the folder: " + ec.message());
    for (const std::string& p : perturbs) {
      sequences.push_back(PerturbedSequence(p, data_dir, plan.work_dir));
    }

    const Timer total;
    std::vector<BenchRun> runs;
    for (const BenchSequence& s : sequences) {
      for (bool recovery : {true, false}) runs.push_back(RunBoth(s, recovery, plan));
    }
    std::printf("slamdb_bench: %zu sequences, mode %s, %.0f s in all\n",
                sequences.size(), ToString(plan.mode), total.ElapsedSeconds());
    PrintComparison(runs);
    PrintStages(runs);
    PrintCosts(runs);
    if (json_out) {
      WriteFileAtomically(json_out->temp_path(), BenchJson(runs, plan.mode));
      json_out->Commit();
    }
    return 0;
  });
}

}  // namespace slamdb
