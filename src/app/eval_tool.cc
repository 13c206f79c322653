// slamdb_eval. The --json object holds:
//   input ("db" | "trajectory"), estimate, ground_truth (paths), alignment
//   ("sim3" | "se3"), max_diff_s, rpe_delta_s,
//   frames (database frame rows, or poses in the trajectory file), poses,
//   gt_poses, matched,
//   ate_rmse_m, ate_mean_m, ate_median_m, ate_max_m, ate_recovered_rmse_m,
//   ate_tracked_rmse_m,
//   rpe_trans_rmse_m, rpe_rot_rmse_deg, rpe_pairs, scale,
//   frame_range ("FIRST:LAST" or null) and ate_frame_range_rmse_m (the ATE
//   of the poses of frames FIRST..LAST, each under its map's alignment;
//   null without --frames or when none of them has an aligned pose),
//   tracked, recovered, online_tcr, overall_tcr, maps_at_end, merges, loops
//   (null for a trajectory file),
//   the scale-consistency fields of app/estimate_io.h (ate_global_rmse_m,
//   window_scale_ratio, displacement_rmse_m, short_stretch_share, ...),
//   maps: [{map_id, poses, matched, aligned, ate_rmse_m, rpe_trans_rmse_m,
//           rpe_rot_rmse_deg, scale}].
// Figures that cannot be computed (no alignment, no RPE pair, no recovered
// frame) are null. "scale" is the alignment scale of the aligned map with the
// most matched poses (see eval/trajectory_eval.h).
#include "app/eval_tool.h"

#include <cstdio>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "app/cli.h"
#include "app/estimate_io.h"
#include "db/database.h"
#include "eval/trajectory_eval.h"
#include "io/trajectory.h"
#include "util/check.h"
#include "util/json.h"
#include "util/output_path.h"
#include "util/string_util.h"

namespace slamdb {
namespace {

constexpr char kProgram[] = "slamdb_eval";

template <typename T, typename F>
auto Apply(const std::optional<T>& v, F f) -> std::optional<decltype(f(*v))> {
  if (!v) return std::nullopt;
  return f(*v);
}

// Frames FIRST..LAST of a database run (--frames) and their ATE.
struct FrameRange {
  frame_t first = 0;
  frame_t last = 0;
  std::optional<ErrorStats> ate;
};

// Parses "FIRST:LAST" (0 <= FIRST <= LAST) given to `flag`; throws
// UsageError.
FrameRange ParseFrameRange(const std::string& text, const std::string& flag) {
  FrameRange range;
  std::tie(range.first, range.last) = ParseIndexRange(text, flag);
  return range;
}

// The ATE of the matched poses whose frames lie in `range`.
std::optional<ErrorStats> FrameRangeAte(const Estimate& est,
                                        const TrajectoryEval& r,
                                        const FrameRange& range) {
  std::vector<double> errors;
  for (const MatchedPose& m : r.matches) {
    const frame_t id = est.frame_ids[m.estimate_index];
    if (m.ate_error && id >= range.first && id <= range.last) {
      errors.push_back(*m.ate_error);
    }
  }
  return ComputeErrorStats(std::move(errors));
}

// Keeps the poses of frames FIRST..LAST alone (--only-frames).
void KeepFrames(const FrameRange& range, Estimate* est) {
  std::vector<EvalPose> poses;
  std::vector<frame_t> frame_ids;
  for (size_t i = 0; i < est->poses.size(); ++i) {
    const frame_t id = est->frame_ids[i];
    if (id < range.first || id > range.last) continue;
    poses.push_back(est->poses[i]);
    frame_ids.push_back(id);
  }
  est->poses = std::move(poses);
  est->frame_ids = std::move(frame_ids);
}

std::string RangeText(const FrameRange& range) {
  return std::to_string(range.first) + ":" + std::to_string(range.last);
}

std::string JsonReport(const Estimate& est, const std::string& gt_path,
                       size_t gt_poses, const TrajectoryEvalOptions& options,
                       const TrajectoryEval& r,
                       const std::optional<FrameRange>& range) {
  JsonWriter w;
  w.BeginObject();
  w.Field("input", est.kind);
  w.Field("estimate", est.path);
  w.Field("ground_truth", gt_path);
  w.Field("alignment",
          options.alignment == AlignmentType::kSim3 ? "sim3" : "se3");
  w.Field("max_diff_s", options.max_time_difference);
  w.Field("rpe_delta_s", options.rpe_delta);
  w.Field("frames", est.frames);
  w.Field("poses", r.poses);
  w.Field("gt_poses", gt_poses);
  w.Field("matched", r.matched);
  w.Field("ate_rmse_m",
          Apply(r.ate, [](const ErrorStats& s) { return s.rmse; }));
  w.Field("ate_mean_m",
          Apply(r.ate, [](const ErrorStats& s) { return s.mean; }));
  w.Field("ate_median_m",
          Apply(r.ate, [](const ErrorStats& s) { return s.median; }));
  w.Field("ate_max_m", Apply(r.ate, [](const ErrorStats& s) { return s.max; }));
  w.Field("ate_recovered_rmse_m",
          Apply(r.ate_recovered, [](const ErrorStats& s) { return s.rmse; }));
  w.Field("ate_tracked_rmse_m",
          Apply(r.ate_tracked, [](const ErrorStats& s) { return s.rmse; }));
  w.Field("rpe_trans_rmse_m",
          Apply(r.rpe, [](const RpeStats& s) { return s.trans_rmse; }));
  w.Field("rpe_rot_rmse_deg",
          Apply(r.rpe, [](const RpeStats& s) { return s.rot_rmse_deg; }));
  w.Field("rpe_pairs", r.rpe ? r.rpe->pairs : size_t{0});
  w.Field("scale", r.scale);
  w.Field("frame_range",
          Apply(range, [](const FrameRange& f) { return RangeText(f); }));
  w.Field("ate_frame_range_rmse_m",
          range && range->ate ? std::optional<double>(range->ate->rmse)
                              : std::nullopt);
  w.Field("tracked",
          Apply(est.tcr, [](const TcrStats& t) { return t.tracked; }));
  w.Field("recovered",
          Apply(est.tcr, [](const TcrStats& t) { return t.recovered; }));
  w.Field("online_tcr", est.tcr ? est.tcr->online_tcr : std::nullopt);
  w.Field("overall_tcr", est.tcr ? est.tcr->overall_tcr : std::nullopt);
  w.Field("maps_at_end", est.maps_at_end);
  w.Field("merges", est.merges);
  w.Field("loops", est.loops);
  WriteConsistencyFields(r.consistency, options, true, &w);
  w.Key("maps").BeginArray();
  for (const MapEval& m : r.maps) {
    w.BeginObject();
    w.Field("map_id", m.map_id);
    w.Field("poses", m.poses);
    w.Field("matched", m.matched);
    w.Field("aligned", m.gt_from_estimate.has_value());
    w.Field("ate_rmse_m",
            Apply(m.ate, [](const ErrorStats& s) { return s.rmse; }));
    w.Field("rpe_trans_rmse_m",
            Apply(m.rpe, [](const RpeStats& s) { return s.trans_rmse; }));
    w.Field("rpe_rot_rmse_deg",
            Apply(m.rpe, [](const RpeStats& s) { return s.rot_rmse_deg; }));
    w.Field("scale",
            Apply(m.gt_from_estimate, [](const Sim3d& s) { return s.scale; }));
    w.EndObject();
  }
  w.EndArray();
  w.EndObject();
  return w.str() + "\n";
}

std::string TableReport(const Estimate& est, const std::string& gt_path,
                        size_t gt_poses, const TrajectoryEvalOptions& options,
                        const TrajectoryEval& r,
                        const std::optional<FrameRange>& range) {
  std::ostringstream s;
  const auto row = [&s](const char* label, const std::string& text) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%-15s", label);
    s << buf << text << "\n";
  };
  const auto stats = [](const std::optional<ErrorStats>& e,
                        const char* none = "no aligned map") {
    if (!e) return "n/a (" + std::string(none) + ")";
    return "rmse " + FormatOptional("%.6f", e->rmse) + "  mean " + FormatOptional("%.6f", e->mean) +
           "  median " + FormatOptional("%.6f", e->median) + "  max " +
           FormatOptional("%.6f", e->max) + "  (" + std::to_string(e->count) + " poses)";
  };
  row("ground truth", gt_path + " (" + std::to_string(gt_poses) + " poses)");
  row("estimate", est.path + " (" + est.kind + ": " +
                      std::to_string(est.frames) + " frames, " +
                      std::to_string(r.poses) + " poses)");
  row("alignment",
      std::string(options.alignment == AlignmentType::kSim3 ? "sim3" : "se3") +
          " per map, max diff " + FormatOptional("%.3f", options.max_time_difference) +
          " s, RPE delta " + FormatOptional("%.3f", options.rpe_delta) + " s");
  row("matched", std::to_string(r.matched));
  row("ATE [m]", stats(r.ate));
  if (est.kind == "db") {
    const char* none = r.ate ? "no such pose" : "no aligned map";
    row("ATE tracked", stats(r.ate_tracked, none));
    row("ATE recovered", stats(r.ate_recovered, none));
  }
  if (range) {
    row(("ATE " + RangeText(*range)).c_str(),
        stats(range->ate, "no aligned pose"));
  }
  row("RPE", r.rpe ? "trans rmse " + FormatOptional("%.6f", r.rpe->trans_rmse) +
                         " m  rot rmse " + FormatOptional("%.4f", r.rpe->rot_rmse_deg) +
                         " deg  (" + std::to_string(r.rpe->pairs) + " pairs)"
                   : std::string("n/a (no pair)"));
  row("scale", FormatOptional("%.6f", r.scale));
  s << ConsistencyText(r.consistency, options);
  if (est.tcr) {
    row("TCR", "online " + FormatOptional("%.4f", est.tcr->online_tcr) + "  overall " +
                   FormatOptional("%.4f", est.tcr->overall_tcr) + "  (tracked " +
                   std::to_string(est.tcr->tracked) + ", recovered " +
                   std::to_string(est.tcr->recovered) + " of " +
                   std::to_string(est.tcr->frames) + " frames)");
  }
  if (est.maps_at_end) {
    row("maps", std::to_string(*est.maps_at_end) + " at the end, " +
                    std::to_string(est.merges.value_or(0)) + " merged into another, " +
                    std::to_string(est.loops.value_or(0)) + " loops");
  }
  s << "\n";
  char buf[160];
  std::snprintf(buf, sizeof(buf), "%8s %8s %8s %8s %12s %12s %12s\n", "map_id",
                "poses", "matched", "aligned", "scale", "ate_rmse_m",
                "rpe_trans_m");
  s << buf;
  for (const MapEval& m : r.maps) {
    const std::string scale =
        FormatOptional("%.6f",
            Apply(m.gt_from_estimate, [](const Sim3d& x) { return x.scale; }));
    const std::string ate =
        FormatOptional("%.6f", Apply(m.ate, [](const ErrorStats& e) { return e.rmse; }));
    const std::string rpe = FormatOptional(
        "%.6f", Apply(m.rpe, [](const RpeStats& e) { return e.trans_rmse; }));
    std::snprintf(buf, sizeof(buf), "%8lld %8zu %8zu %8s %12s %12s %12s\n",
                  static_cast<long long>(m.map_id), m.poses, m.matched,
                  m.gt_from_estimate ? "yes" : "no", scale.c_str(), ate.c_str(),
                  rpe.c_str());
    s << buf;
  }
  return s.str();
}

}  // namespace

int RunSlamdbEval(int argc, char** argv) {
  return RunTool(kProgram, [&]() {
    ArgParser args(kProgram,
                   "Evaluates a trajectory against ground truth: ATE (RMSE, mean, median, max) "
                   "after Sim(3) Umeyama alignment (SE(3) with --se3), RPE, online and overall "
                   "trajectory completeness, and the scale consistency (all maps under one "
                   "Sim(3), the scale per window, the displacement error over stretches). "
                   "Association by timestamp; with several maps each is aligned on its own and "
                   "the combined figure is reported too.");
    args.AddOption("gt", "ground truth, TUM format (camera-to-world)");
    args.AddOption("db", "slamdb database of the run");
    args.AddOption("trajectory",
                   "estimated trajectory, TUM format (camera-to-world)");
    args.AddFlag("json", "print one JSON object instead of a table");
    args.AddFlag("se3",
                 "align with SE(3) (scale fixed to 1) instead of Sim(3)");
    args.AddOption("max-diff",
                   "largest timestamp difference of a matched pair, s (0.02)");
    args.AddOption("rpe-delta",
                   "time between the two poses of an RPE pair, s (1.0)");
    args.AddOption("frames",
                   "also the ATE of frames FIRST..LAST alone (with --db; "
                   "same alignment)");
    args.AddOption("only-frames",
                   "evaluate the poses of frames FIRST..LAST alone, alignment "
                   "included (with --db; e.g. the stretch where the ground "
                   "truth holds)");
    args.AddOption("window-poses",
                   "matched poses per window of the window-scale fit (100)");
    args.AddOption("stretch",
                   "length of the displacement stretches, s (1.0)");
    args.Required("gt");
    args.Excludes("db", "trajectory");
    args.Needs("frames", "db");
    args.Needs("only-frames", "db");
    if (!args.ParseOrPrintHelp(argc, argv)) return 0;
    if (args.Has("db") == args.Has("trajectory")) {
      throw UsageError("give exactly one of --db and --trajectory");
    }
    std::optional<FrameRange> range;
    if (args.Has("frames")) {
      range = ParseFrameRange(args.Get("frames"), "--frames");
    }
    TrajectoryEvalOptions options;
    options.alignment =
        args.Has("se3") ? AlignmentType::kSE3 : AlignmentType::kSim3;
    options.max_time_difference =
        args.GetDouble("max-diff", options.max_time_difference);
    options.rpe_delta = args.GetDouble("rpe-delta", options.rpe_delta);
    const int window_poses = args.GetInt("window-poses", 100);
    if (window_poses < 3) throw UsageError("--window-poses must be >= 3");
    options.window_poses = static_cast<size_t>(window_poses);
    options.stretch_seconds = args.GetDouble("stretch", options.stretch_seconds);
    if (!options.Check())
      throw UsageError("--max-diff, --rpe-delta and --stretch must be > 0");

    const std::string gt_path = args.Get("gt");
    const std::vector<GroundTruthPose> gt = ReadGroundTruth(gt_path);
    Estimate est = args.Has("db") ? ReadDatabaseEstimate(args.Get("db"))
                                  : ReadTrajectoryEstimate(args.Get("trajectory"));
    if (args.Has("only-frames")) {
      KeepFrames(ParseFrameRange(args.Get("only-frames"), "--only-frames"), &est);
    }
    const TrajectoryEval result = EvaluateTrajectory(est.poses, gt, options);
    if (range) range->ate = FrameRangeAte(est, result, *range);
    std::cout << (args.Has("json")
                      ? JsonReport(est, gt_path, gt.size(), options, result, range)
                      : TableReport(est, gt_path, gt.size(), options, result,
                                    range));
    return 0;
  });
}

}  // namespace slamdb
