// slamdb_calibrate: refines the run camera's pinhole intrinsics from a
// finished run's map (self-calibration), for the next run.
//
//   slamdb_calibrate --db RUN.db --out CAMERA.yaml [--map N] [--json]
//                    [--overwrite]
//
// One global bundle adjustment over the map's keyframe poses, points and the
// camera's fx, fy, cx, cy and radial distortion k1, k2 (RefineIntrinsics: the
// other coefficients kept, residuals in the pixels where the keypoints were
// detected; --fixed-distortion keeps k1, k2 too). The default map is the one
// with the most keyframes. Prints the given and refined intrinsics with
// their change, the reprojection error before and after, and the next
// command; writes the refined camera in slamdb's camera.yaml format (with
// the run's frame rate), which `slamdb_run --camera` reads. Only image
// measurements are used, never ground truth.
//
// Errors (one line, exit 1, no output file): a database that is not a
// slamdb run, no map with enough keyframes/observations, a solver failure,
// an existing --out without --overwrite.
#pragma once

namespace slamdb {

int RunSlamdbCalibrate(int argc, char** argv);

}  // namespace slamdb
