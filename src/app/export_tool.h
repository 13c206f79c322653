// slamdb_export_colmap: a finished run in COLMAP's formats (issue 5).
//
//   slamdb_export_colmap --db RUN.db --out DIR [--map N | --all-maps]
//                        [--undistorted] [--overwrite]
//
// DIR/database.db is a COLMAP 3.8 database of every frame (keypoints, ORB
// descriptors, slamdb's matches as verified two-view geometries), so
// `colmap mapper --database_path DIR/database.db --image_path DATASET` runs
// on slamdb's own features and matches. DIR/sparse/N holds slamdb's maps as
// COLMAP models (.txt and .bin): by default every map with a posed frame,
// sparse/0, sparse/1, ... in map id order (printed); --map N writes only map
// N, to sparse/0. See src/export/colmap_export.h for ids, coordinates and
// cameras (--undistorted: PINHOLE with the undistorted keypoints instead of
// slamdb's camera model with the keypoints as detected).
//
// DIR may exist if it is empty; a non-empty DIR is refused unless
// --overwrite. Everything is written to a temporary sibling folder and
// renamed to DIR at the end, so a failure leaves no partial output.
#pragma once

namespace slamdb {

int RunSlamdbExportColmap(int argc, char** argv);

}  // namespace slamdb
