// The content of a slamdb_report page for one run: every frame with its
// status, reasons, counts, times and where to draw it, the summary figures in
// the shape of the recovery paper's Table 2 (Dou et al. 2024), the maps, the
// events and the stretches of frames the tracker lost.
//
// The accuracy and completeness figures are not computed here: the caller
// hands in the evaluation exactly as slamdb_eval computes it
// (app/estimate_io.h's EstimateFromFrameRows, then EvaluateTrajectory) and
// the map size and track time as slamdb_run's summary computes them
// (app/run_summary.h's SummarizeRun), so the report's numbers are theirs.
// This layer only arranges them (and averages the recover times).
//
// All functions are pure and thread-compatible, except ReadReportSource,
// which reads a Database (one thread at a time, as the Database itself).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "db/database.h"
#include "eval/trajectory_eval.h"
#include "scene/map_point.h"
#include "scene/types.h"

namespace slamdb {

// What a run's database holds that the report shows.
struct ReportSource {
  std::string db_path;
  std::optional<RunInfo> run;
  std::vector<FrameRow> frames;       // By frame_id.
  std::vector<EventRecord> events;    // By event id.
  std::vector<MapRecord> maps;
  std::vector<MapPointRecord> points;
  std::vector<MapMergeRecord> merges;  // The run's, in order.
  std::vector<MapAtEnd> maps_at_end;   // The maps_at_end view.
};

// Reads every table the report needs. Throws InputError (malformed rows).
ReportSource ReadReportSource(const Database& db);

// The figures of slamdb_run's summary the report shows (SummarizeRun's).
struct ReportRunSummary {
  int64_t maps = 0;
  int64_t keyframes = 0;
  int64_t map_points = 0;  // Not culled.
  std::optional<double> mean_track_ms;
};

// The run's evaluation as slamdb_eval makes it, and its summary.
struct ReportEvaluation {
  // One per frame row with a pose, in row order, as EstimateFromFrameRows
  // makes them (BuildReportRun checks the correspondence).
  std::vector<EvalPose> poses;
  TcrStats tcr;  // ComputeTcr of every row's status.
  // Empty without ground truth; then `trajectory` is nullopt.
  std::string ground_truth_path;
  std::vector<GroundTruthPose> ground_truth;
  TrajectoryEvalOptions options;
  // EvaluateTrajectory(poses, ground_truth, options) when there is one.
  std::optional<TrajectoryEval> trajectory;
  ReportRunSummary summary;
};

// Where a frame is drawn in the trajectory plots.
enum class PlotPosition {
  kNone,         // Not drawn (no pose and no ground truth for it).
  kAligned,      // Its estimated position after its map's alignment.
  kEstimate,     // Its estimated position in its map's own frame (no GT).
  kGroundTruth,  // Its ground-truth position: no pose, or its map not aligned.
};

const char* ToString(PlotPosition p);

struct ReportFrame {
  frame_t frame_id = kInvalidFrameId;
  double timestamp = 0;
  FrameStatus status = FrameStatus::kLost;
  FailureReason reason = FailureReason::kNone;
  FailureReason lost_reason = FailureReason::kNone;
  map_t map_id = kInvalidMapId;
  int num_matched_points = 0;
  std::optional<double> track_ms;
  std::optional<double> recover_ms;
  bool is_keyframe = false;
  PlotPosition position_source = PlotPosition::kNone;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // Unless kNone.
  // The camera's orientation in the same frame (world_from_cam rotation):
  // its map's alignment times its estimate (kAligned), its estimate
  // (kEstimate) or its ground truth (kGroundTruth). Identity for kNone.
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  // Distance to the ground truth after the map's alignment (ATE term).
  std::optional<double> ate_error;
  // Map points (all maps) created by the frames up to this one, and those of
  // them not culled at the end of the run (the database keeps no culling
  // time); at the last frame, the latter is the summary's map_points.
  int64_t points_created = 0;
  int64_t points_kept = 0;
};

// Why the tracker did not track a frame: lost_reason when the frame was
// recovered or given up, else its reason (kNone for tracked frames).
FailureReason TrackerReason(const ReportFrame& frame);

// The summary table row of a run (the recovery paper's Table 2 and a few
// more). nullopt where a figure does not apply (no ground truth, no aligned
// map, no RPE pair, no frame with a recover time).
struct ReportFigures {
  int64_t frames = 0;
  int64_t tracked = 0;
  int64_t recovered = 0;
  int64_t untracked = 0;      // lost + unrecoverable.
  int64_t unrecoverable = 0;
  std::optional<double> online_tcr;   // slamdb_eval's online_tcr.
  std::optional<double> overall_tcr;  // slamdb_eval's overall_tcr.
  size_t matched = 0;                 // Poses associated with the GT.
  std::optional<double> ate_rmse_m;   // slamdb_eval's ate_rmse_m, ...
  std::optional<double> ate_tracked_rmse_m;
  std::optional<double> ate_recovered_rmse_m;
  std::optional<double> rpe_trans_rmse_m;
  std::optional<double> rpe_rot_rmse_deg;
  std::optional<double> scale;
  // Scale consistency (eval/scale_consistency.h, slamdb_eval's figures of the
  // same names): the scale of one alignment over every matched pose of every
  // map, the smallest and largest window scale (absolute, not relative to
  // global_scale) and their ratio, the displacement error of the
  // stretch_seconds stretches and the share of those under half the true
  // displacement (short / counted).
  std::optional<double> global_scale;
  std::optional<double> window_scale_min;
  std::optional<double> window_scale_max;
  std::optional<double> window_scale_ratio;
  std::optional<double> displacement_rmse_m;
  size_t stretches = 0;
  size_t counted_stretches = 0;
  size_t short_stretches = 0;
  std::optional<double> short_stretch_share;
  // slamdb_run's summary: maps rows, keyframe flags, points not culled, mean
  // track_ms over the frames with one (ReportEvaluation::summary).
  int64_t maps = 0;
  int64_t keyframes = 0;
  int64_t map_points = 0;
  std::optional<double> mean_track_ms;
  // Mean recover_ms over the frames the recovery worker processed
  // (recovered or unrecoverable), and how many those are.
  std::optional<double> mean_recover_ms;
  int64_t recover_frames = 0;
  // The maps the run ends with (the maps_at_end view: not merged into
  // another) and the run's merges, in order.
  int64_t maps_at_end = 0;
  std::vector<MapMergeRecord> merges;
};

// A maximal run of consecutive frames the tracker did not track.
struct LossStretch {
  frame_t first = kInvalidFrameId;
  frame_t last = kInvalidFrameId;
  int64_t frames = 0;
  int64_t recovered = 0;
  int64_t unrecoverable = 0;
  int64_t lost = 0;  // Still lost at the end of the run.
  std::vector<FailureReason> tracker_reasons;  // Distinct, ascending.
  // "init at frame 34", "relocalization at frame 361", "end of run",
  // "reinit at frame 386 (frame 360 its reference frame)" when the next
  // frame became tracked as the reference of a later (re)initialization, or
  // "tracked again at frame N" when no event explains the next frame.
  std::string ended_by;
};

struct ReportMap {
  map_t map_id = kInvalidMapId;
  frame_t created_frame_id = kInvalidFrameId;
  MapReason reason = MapReason::kInit;
  int64_t posed_frames = 0;
  int64_t keyframes = 0;
  int64_t points = 0;  // Not culled.
  bool aligned = false;
  std::optional<double> scale;
  std::optional<double> ate_rmse_m;
  // The map it was merged into and the keyframe that recognized it
  // (kInvalid* when it was not merged in this run).
  map_t merged_into = kInvalidMapId;
  frame_t merged_at_frame = kInvalidFrameId;
};

// One window of the scale-consistency evaluation: `poses` consecutive matched
// poses (timestamp order, across maps) with their own Sim(3) fit onto the
// ground truth.
struct ReportWindowScale {
  frame_t first_frame = kInvalidFrameId;  // Of the window's first pose.
  frame_t last_frame = kInvalidFrameId;   // Of its last pose.
  double start_time = 0;
  double end_time = 0;
  size_t poses = 0;
  std::optional<double> scale;  // The window's Sim(3) scale; nullopt: degenerate.
  // scale over ReportFigures::global_scale: 1 when the window agrees with the
  // whole run; nullopt when the window is degenerate.
  std::optional<double> relative_scale;
};

// The map points of a run's 3-D view, in the frames' `position` frame: the
// ground truth's after each map's alignment (slamdb_eval's per-map Sim(3), as
// the trajectory plots), or each map's own coordinates without ground truth.
struct ReportPointCloud {
  int64_t points = 0;    // Not culled, all maps (the summary's map_points).
  int64_t drawable = 0;  // Of those, in an aligned map (all without GT).
  // An even subsample of the drawable points by point_id, at most the
  // max_points of BuildReportPointCloud: with n drawable, all of them when
  // n <= max_points, else the (k * n / max_points)-th for k < max_points.
  std::vector<Eigen::Vector3d> positions;
  std::vector<map_t> map_ids;  // Of each position.
};

// At most this many map points in a report's 3-D view (the page size).
constexpr size_t kReportViewMaxPoints = 20000;

// The points of `points` not culled, of an aligned map of `eval` (every map
// when `eval` is nullopt: no ground truth), subsampled to max_points.
// Deterministic: the input's order does not matter (by point_id).
ReportPointCloud BuildReportPointCloud(const std::vector<MapPointRecord>& points,
                                       const std::optional<TrajectoryEval>& eval,
                                       size_t max_points);

struct ReportRun {
  std::string label;  // Column heading, e.g. "A: with.db".
  std::string db_path;
  std::optional<RunInfo> run;
  std::string ground_truth_path;  // Empty without ground truth.
  TrajectoryEvalOptions options;   // Of the evaluation.
  ReportFigures figures;
  std::vector<ReportFrame> frames;  // By frame_id.
  // The ground-truth positions within the run's time span (by time).
  std::vector<Eigen::Vector3d> ground_truth_positions;
  std::vector<ReportMap> maps;       // By map_id.
  std::vector<EventRecord> events;   // As stored.
  std::vector<LossStretch> loss_stretches;
  // The 3-D view's map points (its cameras are `frames`: position, rotation).
  ReportPointCloud cloud;
  // The evaluation's windows, in time order; empty without ground truth (or
  // when the matched poses are degenerate).
  std::vector<ReportWindowScale> window_scales;

  bool has_ground_truth() const { return !ground_truth_path.empty(); }
};

// Throws CheckError when `evaluation.poses` does not correspond to the posed
// rows of `source` (API misuse). `max_view_points`: BuildReportPointCloud's.
ReportRun BuildReportRun(const ReportSource& source,
                         const ReportEvaluation& evaluation,
                         std::string label,
                         size_t max_view_points = kReportViewMaxPoints);

// The figures alone (BuildReportRun's `figures`).
ReportFigures ComputeReportFigures(const ReportSource& source,
                                   const ReportEvaluation& evaluation);

// The stretches of consecutive untracked frames of `frames` (by frame_id),
// with the event that ended each.
std::vector<LossStretch> FindLossStretches(
    const std::vector<ReportFrame>& frames,
    const std::vector<EventRecord>& events);

// Directions for the trajectory plots: the rows are the principal axes of
// `points` by decreasing spread (top view: rows 0 and 1; side view: rows 0
// and 2), each signed so that its largest component is positive
// (deterministic). Identity for fewer than 2 points.
Eigen::Matrix3d PlotAxes(const std::vector<Eigen::Vector3d>& points);

}  // namespace slamdb
