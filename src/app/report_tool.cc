#include "app/report_tool.h"

#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "app/cli.h"
#include "app/estimate_io.h"
#include "app/run_summary.h"
#include "db/database.h"
#include "eval/trajectory_eval.h"
#include "report/html_report.h"
#include "report/report_model.h"
#include "util/check.h"
#include "util/output_path.h"

namespace slamdb {
namespace {

constexpr char kProgram[] = "slamdb_report";

std::string BaseName(const std::string& path) {
  return std::filesystem::path(path).filename().string();
}

// Whether `a` and `b` name the same file (when both exist) or the same path.
bool SamePath(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (std::filesystem::equivalent(a, b, ec) && !ec) return true;
  const auto ca = std::filesystem::weakly_canonical(a, ec);
  if (ec) return false;
  const auto cb = std::filesystem::weakly_canonical(b, ec);
  return !ec && ca == cb;
}

// The run of `db_path` with slamdb_eval's evaluation against `gt` (none when
// `gt` is null) and slamdb_run's summary figures.
ReportRun ReadRun(const std::string& db_path, const std::string& gt_path,
                  const std::vector<GroundTruthPose>* gt, std::string label) {
  if (!PathExists(db_path)) throw InputError(db_path + ": no such file");
  const Database db(db_path, Database::Mode::kReadOnly);
  const ReportSource source = ReadReportSource(db);
  // As slamdb_eval: ReadDatabaseEstimate is EstimateFromFrameRows of the
  // rows, evaluated with the default options.
  const Estimate est = EstimateFromFrameRows(source.frames, db_path);
  ReportEvaluation evaluation;
  evaluation.poses = est.poses;
  evaluation.tcr = *est.tcr;
  const RunSummary summary = SummarizeRun(db, source.frames, 0, StageTimes{}, nullptr);
  evaluation.summary.maps = summary.maps;
  evaluation.summary.keyframes = summary.keyframes;
  evaluation.summary.map_points = summary.map_points;
  evaluation.summary.mean_track_ms = summary.mean_track_ms;
  if (gt != nullptr) {
    evaluation.ground_truth_path = gt_path;
    evaluation.ground_truth = *gt;
    evaluation.trajectory = EvaluateTrajectory(est.poses, *gt, evaluation.options);
  }
  return BuildReportRun(source, evaluation, std::move(label));
}

}  // namespace

int RunSlamdbReport(int argc, char** argv) {
  return RunTool(kProgram, [&]() {
    ArgParser args(kProgram,
                   "Writes one self-contained HTML page (inline CSS, SVG and small scripts; no "
                   "network) of one run, or of several side by side: the summary table, the "
                   "status of every frame, and per run the trajectory's top and side views, a "
                   "rotatable 3-D view of the map points and cameras, the per-frame timeline, "
                   "with --gt the Sim(3) scale of each window of 100 matched poses over time, "
                   "the loss stretches, the maps and the events. ATE, RPE, TCR and the scale "
                   "consistency figures equal slamdb_eval --json's.");
    args.AddOption("db",
                   "database of a slamdb run (not changed); repeat for a side-by-side "
                   "comparison (e.g. with and without recovery)");
    args.AddOption("gt",
                   "ground truth, TUM format (camera-to-world): one for every database, "
                   "or one per --db in the same order");
    args.AddOption("out", "the HTML page to write (must not exist unless --overwrite)");
    args.AddOption("title", "page title (default: slamdb report and the database names)");
    args.AddFlag("overwrite", "replace an existing output file");
    args.Required("db");
    args.Required("out");
    if (!args.ParseOrPrintHelp(argc, argv)) return 0;
    const std::vector<std::string> dbs = args.GetAll("db");
    const std::vector<std::string> gts = args.GetAll("gt");
    if (gts.size() > 1 && gts.size() != dbs.size()) {
      throw UsageError("give one --gt for all databases or one per --db (" +
                       std::to_string(dbs.size()) + " --db, " + std::to_string(gts.size()) +
                       " --gt)");
    }
    const std::string out = args.Get("out");
    for (const std::string& db : dbs) {
      if (SamePath(out, db)) throw InputError(out + ": is an input database (--db)");
    }
    for (const std::string& gt : gts) {
      if (SamePath(out, gt)) throw InputError(out + ": is an input ground truth (--gt)");
    }

    // Read and check every input before creating the output.
    std::map<std::string, std::vector<GroundTruthPose>> ground_truths;
    for (const std::string& gt : gts) {
      if (!ground_truths.count(gt)) ground_truths.emplace(gt, ReadGroundTruth(gt));
    }
    std::vector<ReportRun> runs;
    std::string names;
    for (size_t k = 0; k < dbs.size(); ++k) {
      std::string label = BaseName(dbs[k]);
      if (dbs.size() > 1) label = std::string(1, static_cast<char>('A' + k % 26)) + ": " + label;
      const std::string gt = gts.empty() ? "" : gts.size() == 1 ? gts[0] : gts[k];
      runs.push_back(
          ReadRun(dbs[k], gt, gt.empty() ? nullptr : &ground_truths.at(gt), label));
      names += (k ? ", " : "") + BaseName(dbs[k]);
    }
    HtmlReportOptions options;
    options.title = args.GetOptional("title").value_or("slamdb report: " + names);
    if (!options.Check()) throw UsageError("--title must not be empty");
    const std::string html = RenderHtmlReport(runs, options);

    ScopedOutput output(out, ScopedOutput::Kind::kFile, args.Has("overwrite"));
    WriteFileAtomically(output.temp_path(), html);
    output.Commit();
    std::printf("%s: %s (%zu run%s, %.0f KB)\n", kProgram, out.c_str(), runs.size(),
                runs.size() == 1 ? "" : "s", static_cast<double>(html.size()) / 1024.0);
    for (const ReportRun& r : runs) {
      const ReportFigures& f = r.figures;
      std::printf("  %s: %lld frames, %lld tracked, %lld recovered, %lld lost; %zu loss "
                  "stretch%s\n",
                  r.label.c_str(), static_cast<long long>(f.frames),
                  static_cast<long long>(f.tracked), static_cast<long long>(f.recovered),
                  static_cast<long long>(f.untracked), r.loss_stretches.size(),
                  r.loss_stretches.size() == 1 ? "" : "es");
    }
    return 0;
  });
}

}  // namespace slamdb
