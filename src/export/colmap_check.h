// Cross-check of a slamdb run against COLMAP reconstructions of the same
// images (issue 5): which frames both register, which only one of them, and
// how far COLMAP's poses are from slamdb's after a similarity alignment.
//
// Matching: a COLMAP image is the slamdb frame whose image_path equals its
// name (the export names images so, and COLMAP's own feature extractor does
// when it is given the dataset folder and the frames' paths). COLMAP images
// of no slamdb frame are counted and otherwise ignored.
//
// Alignment: slamdb's maps have their own scale and origin, so every pair
// (COLMAP model, slamdb map) with at least `min_common_frames` frames posed
// by both is aligned on its own, by slamdb_from_colmap, a Sim(3) from
// COLMAP's world to the slamdb map's: its rotation is the chordal L2 mean of
// the frames' rotations slamdb_world_from_cam * COLMAP's cam_from_world (the
// rotation closest to their sum), its scale and translation the least-squares
// fit of COLMAP's camera centres onto slamdb's given that rotation. The
// orientations fix the rotation even when the centres are (nearly) collinear,
// as on a straight drive, where Umeyama's rotation about the line is noise.
// Errors are in slamdb's units. When that scale comes out <= 0 (the centres
// contradict the orientations: a broken reconstruction), the Sim(3) is
// Umeyama's on the centres alone (geometry/align.h). The pair is not aligned
// (nullopt) when either set of centres is all equal or Umeyama's problem is
// degenerate. The fit is robust to a few wrong poses: after the fit on all
// common frames it is fitted again on the frames that agree (both thresholds
// below), until that set stops changing (at most kMaxRealignments times);
// when fewer than `min_common_frames` frames (or less than half) would
// remain, the last fit is kept.
//
// Disagreement of a frame posed by both, under its pair's alignment:
// - rotation: the angle between slamdb's camera orientation and COLMAP's
//   mapped into slamdb's world (slamdb_from_colmap.rotation * COLMAP's
//   world_from_cam rotation), degrees;
// - position: |slamdb_from_colmap * COLMAP centre - slamdb centre|, slamdb
//   units, and that divided by the trajectory length of the slamdb map (the
//   summed distance between consecutive posed frames of the map, in frame id
//   order).
// A frame disagrees when its rotation exceeds max_rotation_deg or its
// relative position exceeds max_position_rel; else it agrees.
//
// A frame registered in several COLMAP models is judged in the aligned model
// that shares the most frames with its map (else the first model holding it).
//
// Window scales (issue 20): agreement frame by frame cannot see a scale that
// drifts slowly, since the robust fit follows it and each frame stays close.
// So the common frames of every aligned pair, in frame id order, are cut into
// windows of `window_frames` consecutive frames (a remainder of fewer than
// half a window joins the last window, as eval/scale_consistency.h does), and
// each window gets its own fit (the same fit as the pair's, on the window's
// frames alone). A window's relative scale is the pair's slamdb-per-COLMAP
// scale over the window's: the scale of slamdb's window mapped onto COLMAP's,
// relative to the global one; above 1 where slamdb's trajectory is smaller
// (moves less) than COLMAP's, as slamdb_eval's window scales against a ground
// truth. The pair's scale_ratio is the largest relative scale over the
// smallest (1 without drift); the result's is the largest over the pairs.
//
// Verdict of the whole comparison: kAgrees when some frame is posed by both
// in an aligned pair, every such frame agrees and scale_ratio is known and
// at most max_scale_ratio; kDisagrees when a frame disagrees or scale_ratio
// exceeds max_scale_ratio; else kInconclusive (nothing compared, or no pair
// with two window scales: fewer than 1.5 windows of common frames). What the
// verdict is worth depends on whose matches COLMAP reconstructed from: on
// slamdb's own, COLMAP can inherit the same drift.
//
// Thread safety: pure functions on plain values.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "db/database.h"
#include "export/colmap_model.h"
#include "geometry/rigid3.h"
#include "scene/types.h"

namespace slamdb {

struct ColmapCheckOptions {
  // A frame disagrees when its rotation differs by more than this, degrees,
  double max_rotation_deg = 3.0;
  // ... or its position by more than this fraction of the trajectory length
  // of its slamdb map. Both are also the inlier bounds of the robust fit.
  double max_position_rel = 0.02;
  // Frames posed by both that a (model, map) alignment needs (at least 3).
  int min_common_frames = 5;
  // Common frames per window of the window-scale comparison (at least 3).
  int window_frames = 50;
  // The whole comparison agrees only when the largest relative window scale
  // over the smallest is at most this (>= 1).
  double max_scale_ratio = 1.5;

  bool Check() const {
    return max_rotation_deg > 0 && max_position_rel > 0 && min_common_frames >= 3 &&
           window_frames >= 3 && max_scale_ratio >= 1;
  }
};

// Re-fits of the robust alignment after the first least-squares fit.
constexpr int kMaxRealignments = 10;

// A COLMAP model and where it came from ("mapped/0"), for the report.
struct NamedColmapModel {
  std::string name;
  ColmapModel model;
};

enum class ColmapVerdict {
  kAgrees,         // Registered by both, within both thresholds.
  kDisagrees,      // Registered by both, beyond a threshold.
  kNotRegistered,  // Posed by slamdb, in no COLMAP model.
  kNotAligned,     // Registered by both, but its (model, map) pair has too
                   // few common frames or they are degenerate (collinear).
  kNotPosed,       // Not posed by slamdb (lost or unrecoverable).
};
// "agrees", "disagrees", "not_registered", "not_aligned", "not_posed".
const char* ToString(ColmapVerdict verdict);

// The verdict of a whole comparison (see the top of this header).
enum class ColmapCheckVerdict {
  kAgrees,
  kDisagrees,
  kInconclusive,
};
// "agrees", "disagrees", "inconclusive".
const char* ToString(ColmapCheckVerdict verdict);

// Median, mean and largest value of a set of non-negative errors.
struct DisagreementStats {
  int count = 0;
  double median = 0;  // Mean of the two middle values for an even count.
  double mean = 0;
  double max = 0;
};
// nullopt when `values` is empty.
std::optional<DisagreementStats> ComputeDisagreementStats(std::vector<double> values);

// Frames per slamdb status.
struct StatusCounts {
  int tracked = 0;
  int recovered = 0;
  int lost = 0;
  int unrecoverable = 0;

  void Add(FrameStatus status);
  int total() const { return tracked + recovered + lost + unrecoverable; }
};

// One slamdb frame in the comparison.
struct FrameComparison {
  frame_t frame_id = kInvalidFrameId;
  std::string image_path;
  FrameStatus status = FrameStatus::kLost;
  map_t map_id = kInvalidMapId;  // kInvalidMapId when slamdb did not pose it.
  bool posed_by_slamdb = false;
  // Index into ColmapCheckResult::models of the model it is judged in; -1
  // when no COLMAP model registers it.
  int model_index = -1;
  // Set when the frame is registered by both and its pair is aligned.
  std::optional<double> rotation_deg;
  std::optional<double> position;      // slamdb units.
  std::optional<double> position_rel;  // Fraction of the map's trajectory length.
  // Whether the robust alignment of its pair used it.
  bool alignment_inlier = false;
  ColmapVerdict verdict = ColmapVerdict::kNotPosed;
};

// One window of common frames of an aligned (model, map) pair.
struct ColmapWindowScale {
  frame_t first_frame = kInvalidFrameId;
  frame_t last_frame = kInvalidFrameId;
  int frames = 0;
  // slamdb units per COLMAP unit of the window's own fit; nullopt when the
  // window is degenerate (its fit fails).
  std::optional<double> scale;
  // The pair's scale over the window's (see the top of this header).
  std::optional<double> relative_scale;
};

// The alignment of one COLMAP model to one slamdb map.
struct MapAlignment {
  map_t map_id = kInvalidMapId;
  int common_frames = 0;  // Posed in this map and registered in the model.
  int inliers = 0;        // Frames of the final fit (0 when not aligned).
  double trajectory_length = 0;  // Of the slamdb map, slamdb units.
  std::optional<Sim3d> slamdb_from_colmap;  // nullopt: not aligned.
  // Over the common frames (not only the inliers) when aligned.
  std::optional<DisagreementStats> rotation_deg;
  std::optional<DisagreementStats> position_rel;
  // Window scales over the common frames, in frame id order, when aligned.
  std::vector<ColmapWindowScale> windows;
  std::optional<double> min_relative_scale;
  std::optional<double> max_relative_scale;
  std::optional<double> scale_ratio;  // max / min; nullopt below 2 window scales.
};

struct ModelComparison {
  std::string name;
  int images = 0;           // Registered images of the model.
  int unknown_images = 0;   // Of those, named like no slamdb frame.
  int slamdb_unposed = 0;   // Of those, frames slamdb did not pose.
  std::vector<MapAlignment> alignments;  // Per slamdb map sharing a frame, by map id.
};

struct ColmapCheckResult {
  std::vector<ModelComparison> models;  // In the order given.
  std::vector<FrameComparison> frames;  // Every slamdb frame, by frame id.
  StatusCounts slamdb;                  // Every frame.
  StatusCounts both;         // Posed by slamdb and registered by COLMAP.
  StatusCounts only_slamdb;  // Posed by slamdb, registered by no model.
  StatusCounts only_colmap;  // Not posed by slamdb, registered by a model.
  StatusCounts neither;
  int colmap_registered = 0;  // Distinct slamdb frames in some model.
  int unknown_images = 0;     // Summed over the models.
  // Over the frames posed by both in aligned pairs.
  std::optional<DisagreementStats> rotation_deg;
  std::optional<DisagreementStats> position;
  std::optional<DisagreementStats> position_rel;
  // Verdicts: over the recovered frames, and over every frame posed by both.
  int recovered_agree = 0;
  int recovered_disagree = 0;
  int recovered_not_registered = 0;
  int recovered_not_aligned = 0;
  int agree = 0;
  int disagree = 0;
  // The largest scale_ratio of the aligned pairs; nullopt when none has one.
  std::optional<double> scale_ratio;
  ColmapCheckVerdict verdict = ColmapCheckVerdict::kInconclusive;
};

// Compares slamdb's frames (Database::ReadFrames(), every frame of the run)
// with COLMAP's models. Precondition: options.Check(), distinct frame ids and
// image paths (CheckError otherwise).
ColmapCheckResult CompareWithColmap(const std::vector<FrameRow>& frames,
                                    const std::vector<NamedColmapModel>& models,
                                    const ColmapCheckOptions& options);

// A COLMAP image's pose as slamdb writes poses (qvec is w, x, y, z).
Rigid3d ColmapCamFromWorld(const ColmapImage& image);

// "3-5, 9, 12-40": sorted ids as ranges of consecutive values.
std::string FormatIdRanges(std::vector<frame_t> ids);

}  // namespace slamdb
