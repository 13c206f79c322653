#include "app/matrix_tool.h"

#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <ctime>
#include <exception>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "app/cli.h"
#include "app/estimate_io.h"
#include "app/robustness_matrix.h"
#include "db/database.h"
#include "eval/trajectory_eval.h"
#include "io/dataset.h"
#include "synth/perturb.h"
#include "util/check.h"
#include "util/output_path.h"
#include "util/string_util.h"
#include "util/subprocess.h"
#include "util/timer.h"
#include "util/yaml.h"

namespace slamdb {

namespace {

namespace fs = std::filesystem;

constexpr char kProgram[] = "slamdb_matrix";

// A sequence of --data with what the specs need.
struct MatrixSequence {
  std::string name;
  std::string dir;
  std::string groundtruth;  // Empty: none (no ATE).
  SequenceTiming timing;
};

// The perturbed copy one (cell, seed) runs on.
struct PerturbJob {
  size_t cell = 0;
  int seed = 0;
  std::string dir;  // The sequence as it is for "none".
  std::string groundtruth;
};

// What every run of the matrix shares.
struct MatrixPlan {
  std::string bin, baseline_bin;  // baseline_bin empty: none.
  std::string config_path;        // Empty: the builds' defaults.
  std::string work;
  int jobs = 1;
};

// The folder `--work` names (kept), or a temporary one removed at the end.
class WorkFolder {
 public:
  explicit WorkFolder(const std::optional<std::string>& given) {
    std::error_code ec;
    if (given) {
      path_ = *given;
      fs::create_directories(path_, ec);
      if (ec) throw InputError(path_ + ": cannot create the folder: " + ec.message());
    } else {
      std::string pattern = (fs::temp_directory_path() / "slamdb_matrix_XXXXXX").string();
      if (::mkdtemp(pattern.data()) == nullptr) {
        throw InputError(pattern + ": cannot make a temporary folder");
      }
      path_ = pattern;
      remove_ = true;
    }
    for (const char* sub : {"sequences", "runs"}) {
      fs::create_directories(path_ + "/" + sub, ec);
      if (ec) throw InputError(path_ + "/" + sub + ": cannot create the folder: " + ec.message());
    }
  }
  ~WorkFolder() {
    if (!remove_) return;
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  WorkFolder(const WorkFolder&) = delete;
  WorkFolder& operator=(const WorkFolder&) = delete;

  const std::string& path() const { return path_; }

 private:
  std::string path_;
  bool remove_ = false;
};

// "a,b,c" of --flag as integers in [lo, hi], each once; UsageError naming
// the flag and the value otherwise.
std::vector<int> ParseIntList(const std::string& text, const std::string& flag, int lo, int hi) {
  std::vector<int> out;
  for (const std::string& field : SplitFields(text, ",")) {
    const std::optional<long long> v = ParseInt(field);
    if (!v || *v < lo || *v > hi) {
      throw UsageError("--" + flag + ": bad value '" + field + "' (integers from " +
                       std::to_string(lo) + " to " + std::to_string(hi) + ")");
    }
    if (std::find(out.begin(), out.end(), *v) != out.end()) {
      throw UsageError("--" + flag + " names " + field + " twice");
    }
    out.push_back(static_cast<int>(*v));
  }
  if (out.empty()) throw UsageError("--" + flag + " is empty");
  return out;
}

std::vector<bool> ParseRecovery(const std::string& text) {
  std::vector<bool> out;
  for (const std::string& field : SplitFields(text, ",")) {
    if (field != "on" && field != "off") {
      throw UsageError("--recovery: bad value '" + field + "' (on, off)");
    }
    const bool on = field == "on";
    if (std::find(out.begin(), out.end(), on) != out.end()) {
      throw UsageError("--recovery names " + field + " twice");
    }
    out.push_back(on);
  }
  if (out.empty()) throw UsageError("--recovery is empty");
  return out;
}

// The folder this executable is in (the default --bin).
std::string OwnFolder() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : exe.parent_path().string();
}

std::string RequireTool(const std::string& dir, const std::string& name, const std::string& flag) {
  const std::string program = dir + "/" + name;
  if (::access(program.c_str(), X_OK) != 0) {
    throw InputError(dir + ": no executable " + name + " in the folder (" + flag + ")");
  }
  return program;
}

MatrixSequence OpenMatrixSequence(const std::string& data_dir, const std::string& name) {
  MatrixSequence s;
  s.name = name;
  s.dir = data_dir + "/" + name;
  if (!IsRegularFile(s.dir + "/rgb.txt")) {
    throw InputError(s.dir + ": no such sequence (no rgb.txt)");
  }
  const Dataset dataset = OpenDataset(s.dir);  // Throws InputError naming the problem.
  std::vector<double> timestamps;
  for (const DatasetFrame& f : dataset.frames) timestamps.push_back(f.timestamp);
  s.timing.frames = static_cast<int>(timestamps.size());
  s.timing.fps = FrameRateOfTimestamps(timestamps);
  if (s.timing.frames < 2 || !(s.timing.fps > 0)) {
    throw InputError(s.dir + "/rgb.txt: too few frames or no frame rate");
  }
  if (IsRegularFile(s.dir + "/groundtruth.txt")) s.groundtruth = s.dir + "/groundtruth.txt";
  return s;
}

std::string CellFileName(const MatrixCell& c, int seed) {
  std::string name = c.sequence + "." + c.kind;
  if (c.strength > 0) name += ".s" + std::to_string(c.strength);
  return name + ".seed" + std::to_string(seed);
}

// Whether `dir` is a perturbed sequence made from `input` with exactly
// `specs` and `seed` (its perturbations.json says so).
bool PerturbedSequenceMatches(const std::string& dir, const std::string& input,
                              const std::vector<std::string>& specs, int seed) {
  const std::string record = dir + "/perturbations.json";
  if (!IsRegularFile(record) || !IsRegularFile(dir + "/rgb.txt")) return false;
  try {
    const YamlNode root = ParseYaml(ReadFileToString(record), record);
    if (root.GetString("input") != input || root.GetInt("seed") != seed) return false;
    const YamlNode& given = root.Get("specs");
    if (given.size() != specs.size()) return false;
    for (size_t i = 0; i < specs.size(); ++i) {
      if (given[i].AsString() != specs[i]) return false;
    }
    return true;
  } catch (const std::exception&) {
    return false;  // Unreadable: made again.
  }
}

void MakePerturbedSequence(const MatrixPlan& plan, const MatrixSequence& seq,
                           const MatrixCell& cell, const PerturbJob& job) {
  if (PerturbedSequenceMatches(job.dir, seq.dir, cell.specs, job.seed)) return;
  const std::string log = job.dir + ".log";
  std::error_code ec;
  fs::remove(log, ec);
  std::vector<std::string> words = {plan.bin + "/slamdb_perturb", "--in", seq.dir, "--out",
                                    job.dir, "--seed", std::to_string(job.seed), "--overwrite"};
  for (const std::string& spec : cell.specs) words.insert(words.end(), {"--spec", spec});
  RunLoggedCommand(words, log, "slamdb_perturb");
}

// A number of the summary JSON; nullopt when the key is missing or null.
std::optional<double> Number(const YamlNode& root, const char* key) {
  const YamlNode* n = root.Find(key);
  if (n == nullptr || !n->IsScalar() || n->AsString() == "null") return std::nullopt;
  return n->AsDouble();
}

// The figures of a finished run: its summary JSON, the lost stretches from
// its database's frames, and each map's ATE (the same evaluation as the
// summary's, slamdb_eval's per map).
void ReadRunFigures(const std::string& groundtruth, RunFigures* f) {
  const YamlNode root = ParseYaml(ReadFileToString(f->summary_json), f->summary_json);
  const std::optional<double> frames = Number(root, "frames");
  if (!frames) throw InputError(f->summary_json + ": no \"frames\" in the summary");
  f->frames = static_cast<int64_t>(*frames);
  f->untracked = f->frames - static_cast<int64_t>(Number(root, "tracked").value_or(0));
  f->recovered = static_cast<int64_t>(Number(root, "recovered").value_or(0));
  f->online_tcr = Number(root, "online_tcr");
  f->overall_tcr = Number(root, "overall_tcr");
  f->maps = static_cast<int64_t>(Number(root, "maps").value_or(0));
  f->maps_at_end = static_cast<int64_t>(Number(root, "maps_at_end").value_or(0));
  f->ate_rmse_m = Number(root, "ate_rmse_m");
  f->ate_global_rmse_m = Number(root, "ate_global_rmse_m");
  f->window_scale_ratio = Number(root, "window_scale_ratio");
  f->wall_s = Number(root, "wall_s").value_or(0);

  const Database db(f->db, Database::Mode::kReadOnly);
  const std::vector<FrameRow> rows = db.ReadFrames();
  std::vector<LostFrame> lost;
  for (const FrameRow& row : rows) {
    if (row.status == FrameStatus::kTracked) continue;
    const FailureReason why = row.lost_reason != FailureReason::kNone ? row.lost_reason : row.reason;
    lost.push_back({static_cast<int64_t>(row.frame_id), ToString(why),
                    row.status == FrameStatus::kRecovered});
  }
  f->lost = GroupLostStretches(std::move(lost));
  if (groundtruth.empty()) return;
  const Estimate est = EstimateFromFrameRows(rows, f->db);
  const TrajectoryEval eval = EvaluateTrajectory(est.poses, ReadGroundTruth(groundtruth), {});
  for (const MapEval& m : eval.maps) {
    MapAte a;
    a.map_id = static_cast<int64_t>(m.map_id);
    a.poses = static_cast<int64_t>(m.poses);
    if (m.ate) a.ate_rmse_m = m.ate->rmse;
    f->map_ates.push_back(a);
  }
}

// One slamdb_run of the matrix. A failed run (non-zero exit, a crash, an
// unreadable summary) is recorded, not thrown: the table shows it.
RunFigures RunOne(const MatrixPlan& plan, const PerturbJob& job, const MatrixRun& run,
                  const std::string& name) {
  RunFigures f;
  const std::string prefix = plan.work + "/runs/" + name;
  f.db = prefix + ".db";
  f.summary_json = prefix + ".json";
  f.log = prefix + ".log";
  RemoveDatabaseFiles(f.db);
  for (const std::string& p : {f.summary_json, f.log}) {
    std::error_code ec;
    fs::remove(p, ec);
  }
  const std::string bin = run.baseline ? plan.baseline_bin : plan.bin;
  std::vector<std::string> words = {bin + "/slamdb_run", "--dataset", job.dir, "--db", f.db,
                                    "--sequential", "--overwrite", "--summary-json",
                                    f.summary_json};
  if (!job.groundtruth.empty()) words.insert(words.end(), {"--gt", job.groundtruth});
  if (!plan.config_path.empty()) words.insert(words.end(), {"--config", plan.config_path});
  if (!run.recovery) words.push_back("--no-recovery");
  try {
    RunLoggedCommand(words, f.log, (run.baseline ? "baseline " : "") + std::string("slamdb_run"));
    ReadRunFigures(job.groundtruth, &f);
  } catch (const std::exception& e) {
    RunFigures failed;
    failed.failed = true;
    failed.error = e.what();
    failed.db = f.db;
    failed.summary_json = f.summary_json;
    failed.log = f.log;
    return failed;
  }
  return f;
}

// Calls body(i) for i in [0, n) on up to `jobs` threads; each i once. The
// first exception (lowest i) is rethrown after all threads end; after one,
// no new i starts.
template <typename F>
void RunParallel(size_t n, int jobs, F body) {
  std::atomic<size_t> next{0};
  std::atomic<bool> stop{false};
  std::vector<std::exception_ptr> errors(n);
  const auto worker = [&]() {
    for (size_t i = next++; i < n && !stop; i = next++) {
      try {
        body(i);
      } catch (...) {
        errors[i] = std::current_exception();
        stop = true;
      }
    }
  };
  std::vector<std::thread> threads;
  const size_t count = std::min(n, static_cast<size_t>(std::max(jobs, 1)));
  for (size_t t = 0; t < count; ++t) threads.emplace_back(worker);
  for (std::thread& t : threads) t.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%d %H:%M UTC", &tm);
  return buf;
}

std::string Description() {
  return "The robustness matrix (issue 20) in one command: every sequence of --sequences x kind "
         "of --kinds x strength x seed, each run by slamdb_run --sequential with and without "
         "recovery (and with --baseline-bin, by that build's slamdb_run too), into one markdown "
         "table (--markdown, also printed) and a JSON file of every run's figures (--json). Per "
         "cell: online and overall TCR, maps made and left at the end, ATE of all maps under "
         "one Sim(3), ATE of each map under its own, frames not tracked online, and the lost "
         "stretches with the tracker's reasons (from the database's frames). Each figure is "
         "the mean over the seeds with (min-max) when they differ: the run-to-run noise.\n\n"
         "Kinds: none (the sequence as it is), standby, rotation, blur, dark, noise, occlusion, "
         "object, and combinations joined by '+' (default: none, the seven, blur+object, "
         "dark+occlusion, standby+blur+object). Where: the first of standby/rotation is "
         "inserted before frame 0; the others take turns at 40% of the sequence (one), or "
         "spread from 30% to 60% (several), never overlapping. Lengths are in seconds at the "
         "sequence's frame rate (rgb.txt). Strengths (parameter, length; 2 = the specs of "
         "tools/recovery_bench.sh):\n" +
         MatrixStrengthTable() +
         "\nKinds that draw no random numbers (rotation, blur, occlusion, none) run the first seed "
         "alone. A perturbed sequence is made once per sequence, kind, strength and seed by "
         "BIN/slamdb_perturb into WORK/sequences (reused while its perturbations.json holds the "
         "same specs and seed); runs go to WORK/runs/NAME.{db,json,log}.\n\n"
         "With --baseline-bin, a cell is worse when this build's mean is beyond the baseline's "
         "(lower TCR, more maps at the end, higher global ATE) by more than the noise: the "
         "larger of either build's seed spread and a floor (TCR 0.01, maps 0.5, ATE 0.002 m or "
         "10% of the baseline's); the last line says \"N cells worse beyond noise\". A run "
         "that fails (non-zero exit, crash) shows as failed with its log in the table; the "
         "matrix goes on, and slamdb_matrix then exits 1 after writing its outputs.";
}

void AddMatrixOptions(ArgParser* args) {
  args->AddOption("data", "folder of sequences (../shared/data layout)");
  args->AddOption("sequences", "comma-separated sub-folders of --data (vamr_desk,kitti00_200)");
  args->AddOption("kinds", "comma-separated kinds, combinations joined by '+' (see above)");
  args->AddOption("strengths", "comma-separated strengths, 1 to 3 (1,2,3)");
  args->AddOption("seeds", "comma-separated slamdb_perturb seeds (0,1,2)");
  args->AddOption("recovery", "on, off or on,off (on,off)");
  args->AddOption("config", "parameters (YAML) for every run of both builds");
  args->AddOption("bin", "folder of slamdb_run and slamdb_perturb (the folder of slamdb_matrix)");
  args->AddOption("baseline-bin", "folder of another build's slamdb_run, run on every cell too");
  args->AddOption("jobs", "runs at once (1); the figures do not depend on it");
  args->AddOption("work",
                  "folder for the perturbed sequences and the runs, kept (default: a temporary "
                  "folder, removed at the end)");
  args->AddOption("note", "text for the table's first line, e.g. the commit");
  args->AddOption("markdown", "write the table here (replaced)");
  args->AddOption("json", "write every run's figures here (replaced)");
  args->AddOption("log-level", "error, warning (default), info or debug");
  args->Required("data");
}

// The sequences --sequences names, each once.
std::vector<MatrixSequence> OpenSequences(ArgParser& args, const std::string& data_dir) {
  std::vector<MatrixSequence> sequences;
  for (const std::string& name :
       SplitFields(args.GetOptional("sequences").value_or("vamr_desk,kitti00_200"), ",")) {
    for (const MatrixSequence& s : sequences) {
      if (s.name == name) throw UsageError("--sequences names " + name + " twice");
    }
    sequences.push_back(OpenMatrixSequence(data_dir, name));
  }
  if (sequences.empty()) throw UsageError("--sequences is empty");
  return sequences;
}

const MatrixSequence& SequenceNamed(const std::vector<MatrixSequence>& sequences,
                                    const std::string& name) {
  for (const MatrixSequence& s : sequences) {
    if (s.name == name) return s;
  }
  throw std::logic_error("no sequence " + name);
}

// The kinds --kinds names (or the default ones), each once.
std::vector<MatrixKind> ParseKinds(ArgParser& args) {
  std::vector<MatrixKind> kinds;
  const std::vector<std::string> names =
      args.Has("kinds") ? SplitFields(args.Get("kinds"), ",") : DefaultMatrixKinds();
  for (const std::string& name : names) {
    for (const MatrixKind& k : kinds) {
      if (k.name == name) throw UsageError("--kinds names " + name + " twice");
    }
    kinds.push_back(ParseMatrixKind(name));
  }
  if (kinds.empty()) throw UsageError("--kinds is empty");
  return kinds;
}

// --jobs, --config, --bin and --baseline-bin, checked; the baseline is
// noted in `report`.
MatrixPlan ReadPlan(ArgParser& args, MatrixReport* report) {
  MatrixPlan plan;
  plan.jobs = args.GetInt("jobs", 1);
  if (plan.jobs < 1) throw UsageError("--jobs must be at least 1");
  plan.config_path = args.GetOptional("config").value_or("");
  if (!plan.config_path.empty() && !IsRegularFile(plan.config_path)) {
    throw InputError(plan.config_path + ": no such file (--config)");
  }
  plan.bin = args.GetOptional("bin").value_or(OwnFolder());
  RequireTool(plan.bin, "slamdb_run", "--bin");
  RequireTool(plan.bin, "slamdb_perturb", "--bin");
  if (auto base = args.GetOptional("baseline-bin")) {
    plan.baseline_bin = *base;
    RequireTool(plan.baseline_bin, "slamdb_run", "--baseline-bin");
    report->has_baseline = true;
    report->baseline_bin = plan.baseline_bin;
  }
  return plan;
}

// The cells of the report with their specs, each checked against its
// sequence, and the frames they perturb.
void PlanCells(const std::vector<MatrixSequence>& sequences, const std::vector<MatrixKind>& kinds,
               const std::vector<int>& strengths, const std::vector<int>& seeds,
               MatrixReport* report) {
  std::vector<std::string> names;
  for (const MatrixSequence& s : sequences) names.push_back(s.name);
  report->cells = MatrixCells(names, kinds, strengths, seeds);
  for (MatrixCell& cell : report->cells) {
    const MatrixSequence& seq = SequenceNamed(sequences, cell.sequence);
    const MatrixKind& kind = *std::find_if(
        kinds.begin(), kinds.end(), [&](const MatrixKind& k) { return k.name == cell.kind; });
    cell.specs = MatrixSpecs(kind, cell.strength, seq.timing, seq.name);
    std::vector<PerturbSpec> parsed;
    for (const std::string& s : cell.specs) parsed.push_back(ParsePerturbSpec(s));
    ValidatePerturbSpecs(parsed, seq.timing.frames);
    cell.events = PerturbedOutputFrames(parsed);
  }
}

// One perturbed sequence per (cell, seed), made once by slamdb_perturb
// (a cell without specs runs on the sequence as it is).
std::vector<PerturbJob> MakeSequences(const MatrixReport& report,
                                      const std::vector<MatrixSequence>& sequences,
                                      const MatrixPlan& plan) {
  std::vector<PerturbJob> jobs;
  for (size_t i = 0; i < report.cells.size(); ++i) {
    const MatrixCell& cell = report.cells[i];
    const MatrixSequence& seq = SequenceNamed(sequences, cell.sequence);
    for (int seed : cell.seeds) {
      PerturbJob job;
      job.cell = i;
      job.seed = seed;
      job.dir = cell.specs.empty() ? seq.dir : plan.work + "/sequences/" + CellFileName(cell, seed);
      if (!seq.groundtruth.empty()) {
        job.groundtruth = cell.specs.empty() ? seq.groundtruth : job.dir + "/groundtruth.txt";
      }
      jobs.push_back(job);
    }
  }
  size_t to_make = 0;
  for (const PerturbJob& job : jobs) to_make += !report.cells[job.cell].specs.empty();
  std::atomic<size_t> made{0};
  RunParallel(jobs.size(), plan.jobs, [&](size_t i) {
    const PerturbJob& job = jobs[i];
    const MatrixCell& cell = report.cells[job.cell];
    if (cell.specs.empty()) return;
    MakePerturbedSequence(plan, SequenceNamed(sequences, cell.sequence), cell, job);
    std::fprintf(stderr, "%s: sequence %zu/%zu %s\n", kProgram, ++made, to_make,
                 job.dir.c_str());
  });
  return jobs;
}

// Every run: cell, seed, recovery setting, this build then the baseline.
void RunAll(const std::vector<PerturbJob>& jobs, const MatrixPlan& plan, MatrixReport* report) {
  for (const PerturbJob& job : jobs) {
    for (bool rec : report->recovery) {
      for (bool baseline : {false, true}) {
        if (baseline && !report->has_baseline) continue;
        MatrixRun run;
        run.cell = job.cell;
        run.seed = job.seed;
        run.recovery = rec;
        run.baseline = baseline;
        report->runs.push_back(run);
      }
    }
  }
  std::map<std::pair<size_t, int>, size_t> job_of;  // (cell, seed) -> index.
  for (size_t i = 0; i < jobs.size(); ++i) job_of[{jobs[i].cell, jobs[i].seed}] = i;
  std::atomic<size_t> done{0};
  RunParallel(report->runs.size(), plan.jobs, [&](size_t i) {
    MatrixRun& run = report->runs[i];
    const MatrixCell& cell = report->cells[run.cell];
    const std::string name = CellFileName(cell, run.seed) + (run.recovery ? ".on" : ".off") +
                             (run.baseline ? ".baseline" : "");
    run.figures = RunOne(plan, jobs[job_of.at({run.cell, run.seed})], run, name);
    const RunFigures& f = run.figures;
    std::fprintf(stderr, "%s: run %zu/%zu %s: %s\n", kProgram, ++done, report->runs.size(),
                 name.c_str(),
                 f.failed ? f.error.c_str()
                          : ("online " + FormatOptional("%.3f", f.online_tcr) + ", overall " +
                             FormatOptional("%.3f", f.overall_tcr) + ", " +
                             FormatOptional("%.0f", f.wall_s) + " s")
                                .c_str());
  });
}

// Prints the table, writes the outputs asked for; 1 when a run failed.
int WriteOutputs(const MatrixReport& report, std::optional<ScopedOutput>* markdown_out,
                 std::optional<ScopedOutput>* json_out) {
  const std::string markdown = RenderMatrixMarkdown(report);
  std::fputs(markdown.c_str(), stdout);
  if (*markdown_out) {
    WriteFileAtomically((*markdown_out)->temp_path(), markdown);
    (*markdown_out)->Commit();
  }
  if (*json_out) {
    WriteFileAtomically((*json_out)->temp_path(), RenderMatrixJson(report));
    (*json_out)->Commit();
  }
  size_t failed = 0;
  for (const MatrixRun& run : report.runs) failed += run.figures.failed;
  if (failed == 0) return 0;
  std::fprintf(stderr, "%s: %zu of %zu runs failed (see the table)\n", kProgram, failed,
               report.runs.size());
  return 1;
}

}  // namespace

int RunSlamdbMatrix(int argc, char** argv) {
  return RunTool(kProgram, [&]() {
    ArgParser args(kProgram, Description());
    AddMatrixOptions(&args);
    if (!args.ParseOrPrintHelp(argc, argv)) return 0;
    ApplyLogOptions(kProgram, args);

    // Every input is checked before the first run.
    const std::string data_dir = args.Get("data");
    if (!IsDirectory(data_dir)) throw InputError(data_dir + ": no such folder (--data)");
    const std::vector<MatrixSequence> sequences = OpenSequences(args, data_dir);
    const std::vector<MatrixKind> kinds = ParseKinds(args);
    const std::vector<int> strengths =
        ParseIntList(args.GetOptional("strengths").value_or("1,2,3"), "strengths",
                     kMinMatrixStrength, kMaxMatrixStrength);
    const std::vector<int> seeds =
        ParseIntList(args.GetOptional("seeds").value_or("0,1,2"), "seeds", 0, 1000000);
    MatrixReport report;
    report.recovery = ParseRecovery(args.GetOptional("recovery").value_or("on,off"));
    MatrixPlan plan = ReadPlan(args, &report);
    PlanCells(sequences, kinds, strengths, seeds, &report);
    report.note = args.GetOptional("note").value_or("");
    report.command = args.command_line();
    std::optional<ScopedOutput> markdown_out, json_out;
    WorkFolder work(args.GetOptional("work"));
    plan.work = work.path();
    if (auto path = args.GetOptional("markdown")) {
      markdown_out.emplace(*path, ScopedOutput::Kind::kFile, /*overwrite=*/true);
    }
    if (auto path = args.GetOptional("json")) {
      json_out.emplace(*path, ScopedOutput::Kind::kFile, /*overwrite=*/true);
    }

    const Timer total;
    const std::vector<PerturbJob> jobs = MakeSequences(report, sequences, plan);
    RunAll(jobs, plan, &report);
    report.wall_s = total.ElapsedSeconds();
    report.date = UtcNow();
    return WriteOutputs(report, &markdown_out, &json_out);
  });
}

}  // namespace slamdb
