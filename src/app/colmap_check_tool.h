// slamdb_colmap_check: a finished run cross-checked against COLMAP (issue 5).
//
//   slamdb_colmap_check --db RUN.db --work DIR [--images DATASET]
//                       [--full-pipeline] [--json] [--colmap PATH]
//                       [--mapper-option NAME=VALUE ...]
//                       [--max-rotation-deg D] [--max-position-rel F]
//                       [--min-common-frames N] [--frames FIRST:LAST]
//                       [--frame-step K] [--window-frames N]
//                       [--max-scale-ratio R] [--reuse | --overwrite]
//
// Runs the real `colmap` 3.8 CLI (a subprocess, never linked):
//   1. DIR/export: the run exported as slamdb_export_colmap does (every
//      frame's keypoints, slamdb's matches as verified two-view geometries,
//      the run's calibrated camera);
//   2. DIR/mapped/N: `colmap mapper` on DIR/export/database.db (only the
//      selected frames' images, --image_list_path DIR/mapped_image_list.txt;
//      every frame unless --frames / --frame-step), the camera
//      held fixed (--Mapper.ba_refine_focal_length 0
//      --Mapper.ba_refine_principal_point 0 --Mapper.ba_refine_extra_params 0,
//      plus every --mapper-option NAME=VALUE as --NAME VALUE: COLMAP refuses
//      initial pairs moving mostly along the optical axis, so a car driving
//      forward (KITTI) needs Mapper.init_max_forward_motion=1);
//   3. with --full-pipeline, DIR/full: COLMAP's own pipeline on the images:
//      feature_extractor (SIFT on the CPU, --SiftExtraction.use_gpu 0; one
//      camera with the run's calibration, --ImageReader.single_camera 1
//      --ImageReader.camera_model/camera_params as in the export; only the
//      selected frames, listed in DIR/full/image_list.txt), sequential_matcher
//      (--SiftMatching.use_gpu 0) and the same mapper into DIR/full/sparse/N.
// Every COLMAP command line and its output go to DIR/colmap.log, which
// errors name. Each step's folder is written under a temporary name and
// renamed when COLMAP succeeded, so a folder present is complete. Then every
// model is compared with the run (export/colmap_check.h: a Sim(3) per COLMAP
// model and slamdb map from COLMAP's camera centres to slamdb's, errors in
// slamdb's units, window scales, a verdict of the whole check) and a table
// printed; --json prints the JSON below instead. DIR/check.json always gets
// the JSON. Only the selected frames are compared (--frames FIRST:LAST, every
// --frame-step-th from FIRST). The check's verdict rests on COLMAP's own SIFT
// reconstruction when --full-pipeline ran (its features are independent of
// slamdb's), else on the mapper on slamdb's matches, which can inherit a
// drift the matches carry; the output says which.
//
// DIR is made when missing; an existing non-empty DIR is refused unless
// --overwrite (removes the tool's own outputs in it first) or --reuse (keeps
// the steps already in DIR and runs only the missing ones: e.g. to compare
// again with other thresholds without re-running a mapper that took an hour;
// DIR/export/database.db must hold exactly the run's frames, and each step's
// image list (DIR/mapped_image_list.txt, DIR/full/image_list.txt) the
// selected frames). --images
// defaults to the dataset folder the run recorded. The exit code is 0 when
// the check ran, whatever COLMAP found; user errors (missing database,
// images or colmap, COLMAP failing or making no model) exit 1 with one line.
//
// JSON: {db, images, work, max_rotation_deg, max_position_rel,
//   min_common_frames, frame_range ("FIRST:LAST" | null), frame_step,
//   window_frames, max_scale_ratio, check_verdict ("agrees" | "disagrees" |
//   "inconclusive"), check_verdict_from (the reconstruction's name),
//   check_verdict_features ("slamdb_orb" | "colmap_sift"), mapper_options,
//   frames, tracked, recovered, lost, unrecoverable (the selected frames), maps,
//   reconstructions: [{name ("slamdb_matches" | "colmap_full"),
//     features ("slamdb_orb" | "colmap_sift"), path,
//     colmap_s (null when reused), registered (slamdb frames in a model),
//     unknown_images,
//     models: [{path, images, unknown_images, slamdb_unposed,
//       alignments: [{map_id, common_frames, inliers, trajectory_length,
//         scale (slamdb per COLMAP unit), rotation_median_deg,
//         rotation_max_deg, position_rel_median, position_rel_max,
//         windows: [{first_frame, last_frame, frames, scale (slamdb per
//           COLMAP unit), relative_scale}], min_relative_scale,
//         max_relative_scale, scale_ratio}]}],
//     both: {total, tracked, recovered}, only_slamdb: {total, tracked,
//     recovered}, only_colmap: {total, lost, unrecoverable}, neither: {...},
//     only_slamdb_frames, only_colmap_frames ("3-5, 9": frame id ranges),
//     rotation_deg, position, position_rel: {count, median, mean, max} | null,
//     agree, disagree, scale_ratio (largest over the alignments),
//     check_verdict, recovered: {total, agrees, disagrees, not_registered, not_aligned},
//     frames: [{frame_id, image, status, map_id, model, rotation_deg,
//       position, position_rel, alignment_inlier, verdict}]}]}
// position is in slamdb's units (the frame's map), position_rel a fraction
// of that map's trajectory length; verdict is agrees, disagrees,
// not_registered, not_aligned or not_posed. Absent figures are null.
#pragma once

namespace slamdb {

int RunSlamdbColmapCheck(int argc, char** argv);

}  // namespace slamdb
