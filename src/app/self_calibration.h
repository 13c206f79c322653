// Self-calibration from a finished run (slamdb_calibrate, slamdb_run
// --self-calibrate): RefineIntrinsics over one map of the run's database.
#pragma once

#include <optional>

#include "db/database.h"
#include "estimators/intrinsics_refinement.h"

namespace slamdb {

struct RunCalibration {
  map_t map_id = kInvalidMapId;
  size_t num_keyframes = 0;
  size_t num_points = 0;
  Camera given;  // The run's camera.
  IntrinsicsRefinementResult result;
};

// Refines the camera of the run in `db` from map `map_id`, or from the map
// with the most keyframes when nullopt (options.scale_factor is taken from
// the run's configuration). Throws InputError naming the database when it
// has no or several cameras, no map (or no map `map_id`).
RunCalibration CalibrateFromRun(const Database& db, std::optional<map_t> map_id,
                                IntrinsicsRefinementOptions options);

// Whether a calibration pass run with camera `run` has converged: its
// refinement `refined` moves no pixel of the image (a 9 x 9 grid over it,
// corners included; the ray `run` gives it, projected by `refined`) by
// `tolerance` of the half diagonal or more. A focal length change of 1% moves
// the corners by about 1%; so does a k1 change of 0.01 / r^2 there (vamr_desk:
// 0.008), which a test of fx alone would miss while the distortion still
// moves.
bool CameraConverged(const Camera& run, const Camera& refined, double tolerance = 0.01);

}  // namespace slamdb
