// The pure parts of slamdb_matrix (app/matrix_tool.h), the robustness
// matrix of issue 20: which perturbations each cell gets (kinds, strengths,
// where in the sequence), which seeds it runs, the figures of its runs over
// the seeds, the "worse than the baseline beyond noise" rule, and the
// markdown table and JSON document.
//
// Thread safety: plain values and pure functions.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "synth/perturb.h"

namespace slamdb {

// A kind of the matrix: "none" (the sequence as it is), one slamdb_perturb
// kind ("blur"), or several joined by '+' ("standby+blur+object"), all in one
// run at non-overlapping places.
struct MatrixKind {
  std::string name;               // As given.
  std::vector<PerturbKind> parts;  // Empty for "none".
};

// Throws InputError "unknown kind 'X' in 'NAME' (...)" for an unknown part,
// and for a part named twice.
MatrixKind ParseMatrixKind(const std::string& name);

// The default --kinds: none, the seven kinds alone, and three combinations.
std::vector<std::string> DefaultMatrixKinds();

// Whether slamdb_perturb draws random numbers for the kind (standby jitter,
// dark and noise's sensor noise, the object's texture); the other kinds
// (rotation, blur, occlusion, none) give the same frames for every seed.
bool MatrixKindUsesSeed(const MatrixKind& kind);

// Strengths are 1 (mild), 2 (medium: the specs of tools/recovery_bench.sh)
// and 3 (strong).
constexpr int kMinMatrixStrength = 1;
constexpr int kMaxMatrixStrength = 3;

// How long one perturbation lasts and its slamdb_perturb parameter.
struct MatrixStrength {
  double seconds = 0;
  double param = 0;
};

// Precondition: strength in [kMinMatrixStrength, kMaxMatrixStrength].
MatrixStrength MatrixStrengthOf(PerturbKind kind, int strength);

// The strength table as markdown (one row per kind), for --help and docs.
std::string MatrixStrengthTable();

// A sequence's length and frame rate (from its rgb.txt).
struct SequenceTiming {
  int frames = 0;
  double fps = 0;
};

// The median timestamp step's rate; 0 with fewer than two frames or no step.
double FrameRateOfTimestamps(const std::vector<double>& timestamps);

// slamdb_perturb --spec values of one cell, in order:
// - the first inserting part (standby, rotation) is inserted before frame 0;
// - the other parts take turns at 40% of the sequence (one of them), or
//   spread evenly from 30% to 60% (several), each starting after the one
//   before ends (a gap of one frame at least).
// Counts are round(seconds * fps), at least 1. Empty for "none". Throws
// InputError "KIND at strength S does not fit into SEQUENCE (N frames)" when
// the last one would end past the sequence.
std::vector<std::string> MatrixSpecs(const MatrixKind& kind, int strength,
                                     const SequenceTiming& timing,
                                     const std::string& sequence_name);

// The output frames each spec perturbs or inserts, "FIRST-LAST" in the
// perturbed sequence's numbering (inserted frames shift later ones), in the
// order of `specs` (validated, as MatrixSpecs gives them).
std::vector<std::pair<int, int>> PerturbedOutputFrames(
    const std::vector<PerturbSpec>& specs);

// One cell of the matrix: a sequence, a kind and a strength, run with
// `seeds` (one seed for the kinds that draw no random numbers).
struct MatrixCell {
  std::string sequence;
  std::string kind;
  int strength = 0;  // 0 for "none" (no strength).
  std::vector<int> seeds;
  bool uses_seed = false;
  std::vector<std::string> specs;            // Filled by the tool.
  std::vector<std::pair<int, int>> events;   // Output frames of each spec.
};

// Every sequence x kind x strength, in that order; "none" once per sequence
// (strength 0); a kind that draws no random numbers runs the first seed
// alone. Preconditions: kinds parsed, strengths in range, seeds non-empty.
std::vector<MatrixCell> MatrixCells(const std::vector<std::string>& sequences,
                                    const std::vector<MatrixKind>& kinds,
                                    const std::vector<int>& strengths,
                                    const std::vector<int>& seeds);

// A frame the tracker did not track, with why (its lost_reason).
struct LostFrame {
  int64_t frame_id = 0;
  std::string reason;
  bool recovered = false;  // Registered later by the recovery worker.
};

// Consecutive frames with one reason.
struct LostStretch {
  int64_t first = 0, last = 0;
  std::string reason;
  int64_t recovered = 0;  // Of its frames.
};

// Groups frames (any order) into stretches of consecutive ids and equal
// reason, by ascending id.
std::vector<LostStretch> GroupLostStretches(std::vector<LostFrame> frames);

// "300-344 too_few_matches (40 recovered)"; "12 no_parallax" for one frame.
std::string LostStretchText(const LostStretch& s);

// One map's ATE (under its own Sim(3)); nullopt when it was not aligned.
struct MapAte {
  int64_t map_id = 0;
  int64_t poses = 0;
  std::optional<double> ate_rmse_m;
};

// What one slamdb_run gave.
struct RunFigures {
  bool failed = false;
  std::string error;  // Why, when failed (names the log).
  int64_t frames = 0, maps = 0, maps_at_end = 0;
  int64_t untracked = 0;  // Frames not tracked online (lost, later recovered or not).
  int64_t recovered = 0;
  std::optional<double> online_tcr, overall_tcr;
  std::optional<double> ate_rmse_m;         // Each map under its own Sim(3).
  std::optional<double> ate_global_rmse_m;  // All maps under one Sim(3).
  std::optional<double> window_scale_ratio;
  double wall_s = 0;
  std::vector<MapAte> map_ates;
  std::vector<LostStretch> lost;
  std::string log, db, summary_json;  // Paths.
};

// One run of a cell.
struct MatrixRun {
  size_t cell = 0;  // Index into the report's cells.
  int seed = 0;
  bool recovery = true;
  bool baseline = false;  // --baseline-bin's slamdb_run.
  RunFigures figures;
};

// A figure over the seeds of a cell: mean, min and max of the runs that gave
// it; `missing` counts the runs that gave none (failed, or null).
struct SeedStats {
  int count = 0;
  int missing = 0;
  std::optional<double> mean, min, max;
};

SeedStats AggregateSeeds(const std::vector<std::optional<double>>& values);

// The figures the baseline comparison checks, with the noise floor used
// when the seeds give less spread (one seed, or seeds that agree).
enum class MatrixMetric { kOnlineTcr, kOverallTcr, kMapsAtEnd, kAteGlobal };

struct MetricRule {
  MatrixMetric metric;
  const char* name;
  bool higher_is_better;
  double floor_abs;  // Noise at least this much ...
  double floor_rel;  // ... and this share of the baseline's mean.
};

// online TCR and overall TCR: 0.01; maps at the end: 0.5 (one more map is
// worse); global ATE: 0.002 m or 10% of the baseline's, whichever is more.
const std::vector<MetricRule>& MatrixMetricRules();

// The allowed difference: the larger of either side's seed spread (max -
// min) and the rule's floors.
double NoiseOf(const SeedStats& current, const SeedStats& baseline, const MetricRule& rule);

// Whether `current` is worse than `baseline` by more than NoiseOf: its mean
// beyond the baseline's mean by more than the noise in the bad direction, or
// more runs without the figure (failed or null) than the baseline has.
// Nothing to compare (the baseline has no value either) is not worse.
bool WorseBeyondNoise(const SeedStats& current, const SeedStats& baseline, const MetricRule& rule);

// The whole matrix.
struct MatrixReport {
  std::vector<MatrixCell> cells;
  std::vector<MatrixRun> runs;
  std::vector<bool> recovery;  // The settings run, in order (true = on).
  bool has_baseline = false;
  std::string baseline_bin;
  std::string date;      // UTC, "2026-12-24 21:00".
  std::string note;      // --note (e.g. the commit), may be empty.
  std::string command;
  double wall_s = 0;
};

// A cell and recovery setting where this build is worse than the baseline.
struct WorseCell {
  size_t cell = 0;
  bool recovery = true;
  std::string metric;
  std::string detail;  // "0.912 vs baseline 0.948 (noise 0.010)".
};

std::vector<WorseCell> FindWorseCells(const MatrixReport& report);

// The markdown document: a header (date, note, command), the table of this
// build (one row per cell, a column per figure and recovery setting), with a
// baseline the same table of the baseline build and the worse cells, the
// lost stretches of every run, failed runs with their logs, and the line
// "N cells worse beyond noise" when there is a baseline.
std::string RenderMatrixMarkdown(const MatrixReport& report);

// Every run's raw figures as JSON.
std::string RenderMatrixJson(const MatrixReport& report);

}  // namespace slamdb
