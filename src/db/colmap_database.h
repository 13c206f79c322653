// A COLMAP 3.8 database.db (schema/colmap.sql documents the tables and blob
// layouts): written once by the COLMAP export, read back by tests and by
// tools comparing with COLMAP. slamdb never links COLMAP; this is the file
// format only, so `colmap mapper --database_path` can run on slamdb's own
// features and matches.
//
// Contract:
// - kCreate makes a new file (it must not exist) with COLMAP's exact schema
//   and user_version 3800, in SQLite's default rollback-journal mode, so the
//   closed file is complete by itself (COLMAP switches it to WAL when it
//   opens it). kReadOnly opens an existing COLMAP database.
// - Ids are COLMAP's: cameras and images from 1, image ids below
//   kColmapMaxImageId. Matches of a pair are stored under ColmapPairId from
//   the smaller image id: a call with image_id1 > image_id2 swaps the match
//   columns (and inverts the two-view geometry), as COLMAP does.
// - Every SQLite error becomes an InputError or a CheckError naming the file
//   (db/sqlite_util.h); a row COLMAP's schema rejects (duplicate image name,
//   unknown camera) is a CheckError: a bug in the caller. A malformed blob
//   read back is an InputError naming the file and the row.
//
// Thread safety: one thread at a time, like Database.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

struct sqlite3;

namespace slamdb {

// image_t is uint32 in COLMAP, and the pair id needs ids below this bound.
constexpr uint32_t kColmapMaxImageId = 2147483647;

// COLMAP's id of an unordered image pair: 2147483647 * min + max.
uint64_t ColmapPairId(uint32_t image_id1, uint32_t image_id2);
// The pair (smaller id, larger id) of a pair id.
std::pair<uint32_t, uint32_t> ColmapImagePair(uint64_t pair_id);

// two_view_geometries.config (COLMAP's TwoViewGeometry::ConfigurationType).
enum class ColmapTwoViewConfig : int {
  kUndefined = 0,
  kDegenerate = 1,
  kCalibrated = 2,    // Essential matrix (known cameras).
  kUncalibrated = 3,  // Fundamental matrix.
  kPlanar = 4,
  kPanoramic = 5,
  kPlanarOrPanoramic = 6,
  kWatermark = 7,
  kMultiple = 8,
};

// A cameras row. params are in the order of COLMAP's model `model_id`.
struct ColmapCameraRow {
  uint32_t camera_id = 1;
  int model_id = 1;  // 1 = PINHOLE.
  int64_t width = 0;
  int64_t height = 0;
  std::vector<double> params;
  // True when the focal length is known (COLMAP then trusts it).
  bool prior_focal_length = true;
};

struct ColmapImageRow {
  uint32_t image_id = 0;
  std::string name;  // Relative to the mapper's --image_path.
  uint32_t camera_id = 1;
};

// A keypoint in COLMAP's pixel convention with its affine shape (the 6
// columns COLMAP writes itself).
struct ColmapKeypoint {
  float x = 0, y = 0;
  float a11 = 1, a12 = 0, a21 = 0, a22 = 1;
};

// (point2D index in image 1, point2D index in image 2).
using ColmapMatch = std::pair<uint32_t, uint32_t>;

struct ColmapTwoViewGeometry {
  ColmapTwoViewConfig config = ColmapTwoViewConfig::kUncalibrated;
  std::vector<ColmapMatch> inlier_matches;
  // Zero when unknown, as COLMAP stores what it did not estimate.
  Eigen::Matrix3d F = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d E = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  // cam2_from_cam1 as (qw, qx, qy, qz) and t; zero when unknown.
  Eigen::Vector4d qvec = Eigen::Vector4d::Zero();
  Eigen::Vector3d tvec = Eigen::Vector3d::Zero();

  // The same geometry with the images swapped: matches columns swapped, F
  // and E transposed, H inverted (when not zero), the pose inverted (when
  // known).
  ColmapTwoViewGeometry Swapped() const;
};

class ColmapDatabase {
 public:
  static constexpr int kUserVersion = 3800;

  enum class Mode { kReadOnly, kCreate };

  // Throws InputError: missing file (kReadOnly), existing file (kCreate),
  // not a COLMAP database (kReadOnly), unwritable folder. A file that could
  // not be created completely is removed.
  ColmapDatabase(const std::string& path, Mode mode);
  ~ColmapDatabase();
  ColmapDatabase(const ColmapDatabase&) = delete;
  ColmapDatabase& operator=(const ColmapDatabase&) = delete;

  const std::string& path() const { return path_; }

  // RAII transaction as Database::Transaction: ROLLBACK unless Commit()ed.
  class Transaction {
   public:
    explicit Transaction(ColmapDatabase* db);
    ~Transaction();
    void Commit();

   private:
    ColmapDatabase* db_;
    bool done_ = false;
  };

  // Writing (kCreate only). A camera row before the images using it, an
  // image row before its keypoints, descriptors and matches.
  void WriteCamera(const ColmapCameraRow& camera);
  void WriteImage(const ColmapImageRow& image);
  void WriteKeypoints(uint32_t image_id, const std::vector<ColmapKeypoint>& keypoints);
  // rows x cols bytes, row-major; data.size() must be rows * cols.
  void WriteDescriptors(uint32_t image_id, size_t rows, size_t cols,
                        const std::vector<uint8_t>& data);
  // The putative matches of a pair (image_id1 != image_id2).
  void WriteMatches(uint32_t image_id1, uint32_t image_id2,
                    const std::vector<ColmapMatch>& matches);
  // The verified (inlier) matches and the geometry of a pair, geometry
  // given from image_id1 to image_id2.
  void WriteTwoViewGeometry(uint32_t image_id1, uint32_t image_id2,
                            const ColmapTwoViewGeometry& geometry);

  // Reading, in id order.
  std::vector<ColmapCameraRow> ReadCameras() const;
  std::vector<ColmapImageRow> ReadImages() const;
  // Reads the 2, 4 or 6 column layouts COLMAP accepts (missing shape
  // columns read as the identity shape).
  std::vector<ColmapKeypoint> ReadKeypoints(uint32_t image_id) const;
  // (pair_id, matches from the smaller image id).
  std::vector<std::pair<uint64_t, std::vector<ColmapMatch>>> ReadMatches() const;
  std::vector<std::pair<uint64_t, ColmapTwoViewGeometry>> ReadTwoViewGeometries() const;

 private:
  void CheckSchema();

  std::string path_;
  sqlite3* db_ = nullptr;
  struct Statements;
  std::unique_ptr<Statements> stmts_;
};

// schema/colmap.sql, compiled into the binary.
const char* ColmapSchemaSql();

}  // namespace slamdb
