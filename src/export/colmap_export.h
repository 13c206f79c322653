// Export of a slamdb run to COLMAP (issue 5): a COLMAP 3.8 database.db with
// every frame's features and matches, for `colmap mapper` to reconstruct
// from slamdb's own data, and one sparse model per slamdb map, for COLMAP's
// model tools and GUI.
//
//   DIR/database.db     every frame (tracked or not): image, keypoints,
//                       descriptors; per image pair the union of the frames'
//                       stored matches (frame_matches) and of the
//                       correspondences implied by map points both frames
//                       observe, in `matches` and, as inliers, in
//                       `two_view_geometries`
//   DIR/sparse/N/       the N-th exported map (map id order, maps without a
//                       posed frame skipped): its tracked and recovered
//                       frames, its points that were not culled with their
//                       tracks from the observations table, in .txt and .bin
//
// Ids: COLMAP image id = frame_id + 1 and point3D id = point_id + 1 (COLMAP
// counts from 1); camera ids are slamdb's. Image names are the frames'
// image_path, relative to the dataset folder, so `--image_path DATASET`
// finds the images.
//
// Coordinates (ColmapExportOptions::Coordinates): by default the keypoints
// are where ORB detected them in the image files (raw_u, raw_v) and the
// camera is slamdb's own model with its distortion, PINHOLE, OPENCV or
// FULL_OPENCV: that is what the images at --image_path are, so COLMAP's
// undistortion, the GUI's keypoint overlay, point colours and
// `image_undistorter` are right. kUndistorted writes the undistorted
// keypoints (u, v) that slamdb computes with and the PINHOLE camera of K
// instead, for images undistorted elsewhere. Both add COLMAP's +0.5 pixel
// convention (slamdb's (0, 0) is the centre of the top-left pixel, COLMAP's
// its corner); without distortion both give the same files.
//
// Descriptors are slamdb's 32-byte ORB (cols = 32): COLMAP's matchers need
// 128-byte SIFT and cannot use them, the mapper never reads them; the
// exported matches are what COLMAP reconstructs from.
//
// Thread safety: free functions and a plain value class.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "db/colmap_database.h"
#include "db/database.h"
#include "export/colmap_model.h"
#include "features/keypoint.h"
#include "geometry/camera.h"
#include "scene/types.h"

namespace slamdb {

struct ColmapExportOptions {
  enum class Coordinates {
    kDetected,     // raw_u, raw_v + 0.5 and slamdb's camera model (default).
    kUndistorted,  // u, v + 0.5 and the PINHOLE camera of K.
  };
  Coordinates coordinates = Coordinates::kDetected;
  // Export only this map, into sparse/0; kInvalidMapId: every map.
  map_t map_id = kInvalidMapId;
  // The run's ORB pyramid scale factor: an octave-o keypoint gets the scale
  // scale_factor^o in its COLMAP affine shape.
  double scale_factor = 1.2;
  // slamdb keeps no colour and the export reads no image: every 3-D point
  // gets this one.
  std::array<uint8_t, 3> point_rgb = {128, 128, 128};

  bool Check() const { return scale_factor >= 1.0; }
};

struct ColmapModelSummary {
  map_t map_id = kInvalidMapId;
  std::string dir;  // Relative to the output folder, e.g. "sparse/0".
  int images = 0;
  int points = 0;
  int64_t observations = 0;
  // The mean of the points' errors (mean reprojection error of each track
  // in the exported camera), as `colmap model_analyzer` reports it.
  double mean_error_px = 0;
  // Points with fewer than 2 observations among the map's posed frames
  // (COLMAP's points are triangulated from 2 or more), left out.
  int short_tracks = 0;
  // Observations left out because their keypoint already sees another point
  // (a COLMAP point2D belongs to one 3-D point at most).
  int conflicting_observations = 0;
};

struct ColmapExportSummary {
  int cameras = 0;
  int images = 0;
  int64_t keypoints = 0;
  int image_pairs = 0;
  int calibrated_pairs = 0;  // Both frames posed in the same map.
  int64_t matches = 0;
  // Correspondences dropped because a keypoint was matched to another one of
  // the same image already (COLMAP needs them one-to-one per pair).
  int64_t conflicting_matches = 0;
  std::vector<ColmapModelSummary> models;
  std::vector<map_t> empty_maps;  // Selected maps without a posed frame.
};

// The conversions the export applies (its contract, shared with the tests).
// Throws CheckError for ids COLMAP cannot hold.
uint32_t ColmapImageIdOf(frame_t frame_id);
uint64_t ColmapPoint3dIdOf(point3d_t point_id);
// kDetected: PINHOLE without distortion, OPENCV (fx, fy, cx, cy, k1, k2, p1,
// p2) when k3 is 0, else FULL_OPENCV with k4 = k5 = k6 = 0 (OpenCV's
// five-coefficient model); kUndistorted: PINHOLE. cx, cy + 0.5.
ColmapCamera ToColmapCamera(const Camera& camera, camera_t camera_id,
                            ColmapExportOptions::Coordinates coordinates);
// The keypoint's position in COLMAP's pixel convention.
Eigen::Vector2d ToColmapPixel(const Keypoint& keypoint,
                              ColmapExportOptions::Coordinates coordinates);
// Position plus the affine shape of the ORB orientation and pyramid scale
// (COLMAP's FeatureKeypoint(x, y, scale, orientation)).
ColmapKeypoint ToColmapKeypoint(const Keypoint& keypoint, const ColmapExportOptions& options);
// Where a camera-frame point projects in the exported camera (COLMAP pixel
// convention), distortion included for kDetected.
Eigen::Vector2d ProjectToColmapPixel(const Camera& camera,
                                     ColmapExportOptions::Coordinates coordinates,
                                     const Eigen::Vector3d& point_in_camera);

// Correspondences of image pairs merged from several sources, stored per
// pair (smaller image id, larger image id) from the smaller id. Within a
// pair they are one-to-one, as COLMAP's correspondence graph requires: a
// correspondence whose keypoint already takes part in another one of the
// pair is dropped (a conflict), so earlier sources win; an exact repeat is
// ignored.
class ColmapPairMatches {
 public:
  // True when added. image_id1 != image_id2.
  bool Add(uint32_t image_id1, uint32_t point2d_idx1, uint32_t image_id2, uint32_t point2d_idx2);

  const std::map<std::pair<uint32_t, uint32_t>, std::vector<ColmapMatch>>& pairs() const {
    return pairs_;
  }
  int64_t num_conflicts() const { return num_conflicts_; }

 private:
  // Per pair: keypoint of the smaller image -> its match, and the used
  // keypoints of the larger one.
  struct Used {
    std::unordered_map<uint32_t, uint32_t> first_to_second;
    std::unordered_set<uint32_t> second;
  };
  std::map<std::pair<uint32_t, uint32_t>, std::vector<ColmapMatch>> pairs_;
  std::map<std::pair<uint32_t, uint32_t>, Used> used_;
  int64_t num_conflicts_ = 0;
};

// Writes DIR/database.db and DIR/sparse/N/ from `db` (only read). DIR must
// exist and be empty; the caller makes it a temporary and renames it when
// this returns (app/export_tool.cc), so a failure leaves nothing. Throws
// InputError naming the database for what COLMAP cannot represent (two
// frames with one image_path, a name with whitespace, an unknown --map) or
// a malformed row (a match to a keypoint or frame that does not exist).
ColmapExportSummary ExportColmap(const Database& db, const std::string& dir,
                                 const ColmapExportOptions& options);

}  // namespace slamdb
