#include "db/colmap_database.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <set>

#include "db/byte_order.h"
#include "db/sqlite_util.h"
#include "util/check.h"
#include "util/output_path.h"

namespace slamdb {

using db_internal::CheckSqlite;
using db_internal::ExecuteSql;
using db_internal::ScopedReset;
using db_internal::Statement;

namespace {

constexpr int kBusyTimeoutMs = 5000;

// COLMAP's blobs: little-endian (db/byte_order.h).
using db_internal::GetF32;
using db_internal::GetF64;
using db_internal::GetU32;
using db_internal::GetU64;
using db_internal::PutF32;
using db_internal::PutF64;
using db_internal::PutU32;
using db_internal::PutU64;

std::vector<uint8_t> EncodeMatches(const std::vector<ColmapMatch>& matches) {
  std::vector<uint8_t> out;
  out.reserve(matches.size() * 8);
  for (const ColmapMatch& m : matches) {
    PutU32(m.first, &out);
    PutU32(m.second, &out);
  }
  return out;
}

// Row-major, as COLMAP 3.8 stores F, E and H.
template <int kRows, int kCols>
std::vector<uint8_t> EncodeMatrix(const Eigen::Matrix<double, kRows, kCols>& m) {
  std::vector<uint8_t> out;
  out.reserve(kRows * kCols * 8);
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) PutF64(m(r, c), &out);
  }
  return out;
}

std::vector<ColmapMatch> SwappedMatches(std::vector<ColmapMatch> matches) {
  for (ColmapMatch& m : matches) std::swap(m.first, m.second);
  return matches;
}

void CheckImagePair(uint32_t image_id1, uint32_t image_id2) {
  THROW_CHECK_NE(image_id1, image_id2);
  THROW_CHECK_LT(image_id1, kColmapMaxImageId);
  THROW_CHECK_LT(image_id2, kColmapMaxImageId);
}

// Binds rows, cols, data to parameters first .. first + 2.
void BindMatrixBlob(Statement* s, int first, size_t rows, size_t cols,
                    const std::vector<uint8_t>& data) {
  s->BindInt64(first, static_cast<int64_t>(rows));
  s->BindInt64(first + 1, static_cast<int64_t>(cols));
  s->BindBlob(first + 2, data.data(), data.size());
}

// Reads a rows, cols, data column triple starting at `col`, checking that
// the blob holds rows * cols elements of `element_bytes`.
const uint8_t* MatrixBlob(const Statement& s, int col, size_t element_bytes,
                          const std::string& what, size_t* rows, size_t* cols) {
  const int64_t r = s.ColumnInt64(col);
  const int64_t c = s.ColumnInt64(col + 1);
  size_t size = 0;
  const uint8_t* data = s.ColumnBlob(col + 2, &size);
  if (r < 0 || c < 0 || size != static_cast<size_t>(r) * static_cast<size_t>(c) * element_bytes) {
    throw InputError(what + ": malformed blob: " + std::to_string(size) + " bytes for " +
                     std::to_string(r) + " x " + std::to_string(c) + " elements of " +
                     std::to_string(element_bytes) + " bytes");
  }
  *rows = static_cast<size_t>(r);
  *cols = static_cast<size_t>(c);
  return data;
}

std::vector<ColmapMatch> ReadMatchesBlob(const Statement& s, int col, const std::string& what) {
  size_t rows = 0, cols = 0;
  const uint8_t* data = MatrixBlob(s, col, 4, what, &rows, &cols);
  if (rows > 0 && cols != 2) {
    throw InputError(what + ": malformed blob: matches need 2 columns, not " +
                     std::to_string(cols));
  }
  std::vector<ColmapMatch> matches(rows);
  for (size_t i = 0; i < rows; ++i) {
    matches[i] = {GetU32(data + 8 * i), GetU32(data + 8 * i + 4)};
  }
  return matches;
}

// A fixed-size double blob; NULL or empty reads as zero (COLMAP's rule).
template <int kRows, int kCols>
Eigen::Matrix<double, kRows, kCols> ReadFixedBlob(const Statement& s, int col,
                                                  const std::string& what) {
  Eigen::Matrix<double, kRows, kCols> m = Eigen::Matrix<double, kRows, kCols>::Zero();
  size_t size = 0;
  const uint8_t* data = s.ColumnBlob(col, &size);
  if (size == 0) return m;
  if (size != kRows * kCols * 8) {
    throw InputError(what + ": malformed blob: " + std::to_string(size) + " bytes, " +
                     std::to_string(kRows * kCols * 8) + " expected");
  }
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) m(r, c) = GetF64(data + 8 * (r * kCols + c));
  }
  return m;
}

}  // namespace

uint64_t ColmapPairId(uint32_t image_id1, uint32_t image_id2) {
  if (image_id1 > image_id2) std::swap(image_id1, image_id2);
  return static_cast<uint64_t>(kColmapMaxImageId) * image_id1 + image_id2;
}

std::pair<uint32_t, uint32_t> ColmapImagePair(uint64_t pair_id) {
  const uint64_t id2 = pair_id % kColmapMaxImageId;
  const uint64_t id1 = (pair_id - id2) / kColmapMaxImageId;
  THROW_CHECK_LT(id1, kColmapMaxImageId);
  return {static_cast<uint32_t>(id1), static_cast<uint32_t>(id2)};
}

ColmapTwoViewGeometry ColmapTwoViewGeometry::Swapped() const {
  ColmapTwoViewGeometry out = *this;
  out.inlier_matches = SwappedMatches(inlier_matches);
  out.F = F.transpose();
  out.E = E.transpose();
  if (!H.isZero(0)) out.H = H.inverse();
  if (!qvec.isZero(0)) {
    // cam1_from_cam2 = (R^T, -R^T t) of cam2_from_cam1 = (R, t).
    const Eigen::Quaterniond q(qvec(0), qvec(1), qvec(2), qvec(3));
    const Eigen::Quaterniond q_inv = q.normalized().conjugate();
    out.qvec = Eigen::Vector4d(q_inv.w(), q_inv.x(), q_inv.y(), q_inv.z());
    out.tvec = -(q_inv * tvec);
  }
  return out;
}

struct ColmapDatabase::Statements {
  Statements(sqlite3* db, const std::string& path)
      : begin(db, path, "BEGIN"),
        commit(db, path, "COMMIT"),
        rollback(db, path, "ROLLBACK"),
        insert_camera(db, path,
                      "INSERT INTO cameras (camera_id, model, width, height, params, "
                      "prior_focal_length) VALUES (?1, ?2, ?3, ?4, ?5, ?6)"),
        insert_image(db, path,
                     "INSERT INTO images (image_id, name, camera_id) VALUES (?1, ?2, ?3)"),
        insert_keypoints(db, path,
                         "INSERT INTO keypoints (image_id, rows, cols, data) VALUES (?1, "
                         "?2, ?3, ?4)"),
        insert_descriptors(db, path,
                           "INSERT INTO descriptors (image_id, rows, cols, data) VALUES "
                           "(?1, ?2, ?3, ?4)"),
        insert_matches(db, path,
                       "INSERT INTO matches (pair_id, rows, cols, data) VALUES (?1, ?2, "
                       "?3, ?4)"),
        insert_two_view_geometry(
            db, path,
            "INSERT INTO two_view_geometries (pair_id, rows, cols, data, config, F, E, H, "
            "qvec, tvec) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)"),
        select_cameras(db, path,
                       "SELECT camera_id, model, width, height, params, prior_focal_length "
                       "FROM cameras ORDER BY camera_id"),
        select_images(db, path, "SELECT image_id, name, camera_id FROM images ORDER BY image_id"),
        select_keypoints(db, path, "SELECT rows, cols, data FROM keypoints WHERE image_id = ?1"),
        select_matches(db, path, "SELECT pair_id, rows, cols, data FROM matches ORDER BY pair_id"),
        select_two_view_geometries(db, path,
                                   "SELECT pair_id, rows, cols, data, config, F, E, H, "
                                   "qvec, tvec FROM two_view_geometries ORDER BY pair_id") {}

  Statement begin;
  Statement commit;
  Statement rollback;
  Statement insert_camera;
  Statement insert_image;
  Statement insert_keypoints;
  Statement insert_descriptors;
  Statement insert_matches;
  Statement insert_two_view_geometry;
  Statement select_cameras;
  Statement select_images;
  Statement select_keypoints;
  Statement select_matches;
  Statement select_two_view_geometries;
};

ColmapDatabase::ColmapDatabase(const std::string& path, Mode mode) : path_(path) {
  if (mode == Mode::kCreate) {
    if (PathExists(path)) {
      throw InputError(path + ": already exists (the COLMAP export writes a new database)");
    }
  } else if (!PathExists(path)) {
    throw InputError(path + ": no such file");
  }
  const int flags =
      mode == Mode::kCreate ? SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE : SQLITE_OPEN_READONLY;
  db_ = db_internal::OpenDatabase(path, flags);
  try {
    CheckSqlite(sqlite3_busy_timeout(db_, kBusyTimeoutMs), db_, path_, "busy_timeout");
    if (mode == Mode::kCreate) {
      ExecuteSql(db_, path_, "BEGIN");
      ExecuteSql(db_, path_, ColmapSchemaSql());
      ExecuteSql(db_, path_, "COMMIT");
    } else {
      CheckSchema();
    }
    ExecuteSql(db_, path_, "PRAGMA foreign_keys = ON");
    stmts_ = std::make_unique<Statements>(db_, path_);
  } catch (...) {
    stmts_.reset();
    sqlite3_close(db_);
    db_ = nullptr;
    if (mode == Mode::kCreate) RemoveDatabaseFiles(path);
    throw;
  }
}

ColmapDatabase::~ColmapDatabase() {
  stmts_.reset();
  sqlite3_close(db_);
}

void ColmapDatabase::CheckSchema() {
  const int rc = sqlite3_exec(db_, "SELECT count(*) FROM sqlite_master", nullptr, nullptr, nullptr);
  if (rc == SQLITE_NOTADB) throw InputError(path_ + ": file is not a database");
  CheckSqlite(rc, db_, path_, "reading the schema");
  std::set<std::string> tables;
  Statement s(db_, path_, "SELECT name FROM sqlite_master WHERE type = 'table'");
  while (s.Step()) tables.insert(s.ColumnText(0));
  for (const char* name :
       {"cameras", "images", "keypoints", "descriptors", "matches", "two_view_geometries"}) {
    if (!tables.count(name)) {
      throw InputError(path_ + ": not a COLMAP database (no " + name + " table)");
    }
  }
}

ColmapDatabase::Transaction::Transaction(ColmapDatabase* db) : db_(db) {
  THROW_CHECK(db_ != nullptr);
  THROW_CHECK_MSG(sqlite3_get_autocommit(db_->db_) != 0, "transactions do not nest");
  ScopedReset reset(&db_->stmts_->begin);
  db_->stmts_->begin.Run();
}

ColmapDatabase::Transaction::~Transaction() {
  if (!done_) db_internal::RollbackOpenTransaction(db_->db_, &db_->stmts_->rollback);
}

void ColmapDatabase::Transaction::Commit() {
  db_internal::CommitTransaction(&db_->stmts_->commit, &done_);
}

void ColmapDatabase::WriteCamera(const ColmapCameraRow& camera) {
  THROW_CHECK_GT(camera.camera_id, 0u);
  THROW_CHECK_GT(camera.width, 0);
  THROW_CHECK_GT(camera.height, 0);
  std::vector<uint8_t> params;
  for (double p : camera.params) PutF64(p, &params);
  Statement& s = stmts_->insert_camera;
  ScopedReset reset(&s);
  s.BindInt64(1, camera.camera_id);
  s.BindInt64(2, camera.model_id);
  s.BindInt64(3, camera.width);
  s.BindInt64(4, camera.height);
  s.BindBlob(5, params.data(), params.size());
  s.BindInt64(6, camera.prior_focal_length ? 1 : 0);
  s.Run();
}

void ColmapDatabase::WriteImage(const ColmapImageRow& image) {
  THROW_CHECK_GT(image.image_id, 0u);
  THROW_CHECK_LT(image.image_id, kColmapMaxImageId);
  Statement& s = stmts_->insert_image;
  ScopedReset reset(&s);
  s.BindInt64(1, image.image_id);
  s.BindText(2, image.name);
  s.BindInt64(3, image.camera_id);
  s.Run();
}

void ColmapDatabase::WriteKeypoints(uint32_t image_id,
                                    const std::vector<ColmapKeypoint>& keypoints) {
  std::vector<uint8_t> data;
  data.reserve(keypoints.size() * 24);
  for (const ColmapKeypoint& k : keypoints) {
    for (float v : {k.x, k.y, k.a11, k.a12, k.a21, k.a22}) PutF32(v, &data);
  }
  Statement& s = stmts_->insert_keypoints;
  ScopedReset reset(&s);
  s.BindInt64(1, image_id);
  BindMatrixBlob(&s, 2, keypoints.size(), 6, data);
  s.Run();
}

void ColmapDatabase::WriteDescriptors(uint32_t image_id, size_t rows, size_t cols,
                                      const std::vector<uint8_t>& data) {
  THROW_CHECK_EQ(data.size(), rows * cols);
  Statement& s = stmts_->insert_descriptors;
  ScopedReset reset(&s);
  s.BindInt64(1, image_id);
  BindMatrixBlob(&s, 2, rows, cols, data);
  s.Run();
}

void ColmapDatabase::WriteMatches(uint32_t image_id1, uint32_t image_id2,
                                  const std::vector<ColmapMatch>& matches) {
  CheckImagePair(image_id1, image_id2);
  const std::vector<uint8_t> data =
      EncodeMatches(image_id1 < image_id2 ? matches : SwappedMatches(matches));
  Statement& s = stmts_->insert_matches;
  ScopedReset reset(&s);
  s.BindInt64(1, static_cast<int64_t>(ColmapPairId(image_id1, image_id2)));
  BindMatrixBlob(&s, 2, matches.size(), 2, data);
  s.Run();
}

void ColmapDatabase::WriteTwoViewGeometry(uint32_t image_id1, uint32_t image_id2,
                                          const ColmapTwoViewGeometry& geometry) {
  CheckImagePair(image_id1, image_id2);
  const ColmapTwoViewGeometry g = image_id1 < image_id2 ? geometry : geometry.Swapped();
  Statement& s = stmts_->insert_two_view_geometry;
  ScopedReset reset(&s);
  s.BindInt64(1, static_cast<int64_t>(ColmapPairId(image_id1, image_id2)));
  BindMatrixBlob(&s, 2, g.inlier_matches.size(), 2, EncodeMatches(g.inlier_matches));
  s.BindInt64(5, static_cast<int>(g.config));
  int col = 6;
  for (const Eigen::Matrix3d* m : {&g.F, &g.E, &g.H}) {
    const std::vector<uint8_t> blob = EncodeMatrix<3, 3>(*m);
    s.BindBlob(col++, blob.data(), blob.size());
  }
  const std::vector<uint8_t> qvec = EncodeMatrix<4, 1>(g.qvec);
  const std::vector<uint8_t> tvec = EncodeMatrix<3, 1>(g.tvec);
  s.BindBlob(9, qvec.data(), qvec.size());
  s.BindBlob(10, tvec.data(), tvec.size());
  s.Run();
}

std::vector<ColmapCameraRow> ColmapDatabase::ReadCameras() const {
  Statement& s = stmts_->select_cameras;
  ScopedReset reset(&s);
  std::vector<ColmapCameraRow> cameras;
  while (s.Step()) {
    ColmapCameraRow c;
    c.camera_id = static_cast<uint32_t>(s.ColumnInt64(0));
    c.model_id = static_cast<int>(s.ColumnInt64(1));
    c.width = s.ColumnInt64(2);
    c.height = s.ColumnInt64(3);
    size_t size = 0;
    const uint8_t* data = s.ColumnBlob(4, &size);
    if (size % 8 != 0) {
      throw InputError(path_ + ": camera " + std::to_string(c.camera_id) +
                       " params: malformed blob: " + std::to_string(size) + " bytes");
    }
    for (size_t i = 0; i < size / 8; ++i) c.params.push_back(GetF64(data + 8 * i));
    c.prior_focal_length = s.ColumnInt64(5) != 0;
    cameras.push_back(std::move(c));
  }
  return cameras;
}

std::vector<ColmapImageRow> ColmapDatabase::ReadImages() const {
  Statement& s = stmts_->select_images;
  ScopedReset reset(&s);
  std::vector<ColmapImageRow> images;
  while (s.Step()) {
    images.push_back({static_cast<uint32_t>(s.ColumnInt64(0)), s.ColumnText(1),
                      static_cast<uint32_t>(s.ColumnInt64(2))});
  }
  return images;
}

std::vector<ColmapKeypoint> ColmapDatabase::ReadKeypoints(uint32_t image_id) const {
  Statement& s = stmts_->select_keypoints;
  ScopedReset reset(&s);
  s.BindInt64(1, image_id);
  std::vector<ColmapKeypoint> keypoints;
  if (!s.Step()) return keypoints;
  const std::string what = path_ + ": image " + std::to_string(image_id) + " keypoints";
  size_t rows = 0, cols = 0;
  const uint8_t* data = MatrixBlob(s, 0, 4, what, &rows, &cols);
  if (rows > 0 && cols != 2 && cols != 4 && cols != 6) {
    throw InputError(what + ": " + std::to_string(cols) + " columns (2, 4 or 6 expected)");
  }
  keypoints.resize(rows);
  for (size_t i = 0; i < rows; ++i) {
    const uint8_t* row = data + 4 * cols * i;
    ColmapKeypoint& k = keypoints[i];
    k.x = GetF32(row);
    k.y = GetF32(row + 4);
    if (cols == 4) {
      // (scale, orientation), as COLMAP's FeatureKeypoint constructor.
      const float scale = GetF32(row + 8), angle = GetF32(row + 12);
      k.a11 = scale * std::cos(angle);
      k.a12 = -scale * std::sin(angle);
      k.a21 = scale * std::sin(angle);
      k.a22 = scale * std::cos(angle);
    } else if (cols == 6) {
      k.a11 = GetF32(row + 8);
      k.a12 = GetF32(row + 12);
      k.a21 = GetF32(row + 16);
      k.a22 = GetF32(row + 20);
    }
  }
  return keypoints;
}

std::vector<std::pair<uint64_t, std::vector<ColmapMatch>>> ColmapDatabase::ReadMatches() const {
  Statement& s = stmts_->select_matches;
  ScopedReset reset(&s);
  std::vector<std::pair<uint64_t, std::vector<ColmapMatch>>> out;
  while (s.Step()) {
    const uint64_t pair_id = static_cast<uint64_t>(s.ColumnInt64(0));
    out.emplace_back(pair_id,
                     ReadMatchesBlob(s, 1, path_ + ": matches of pair " + std::to_string(pair_id)));
  }
  return out;
}

std::vector<std::pair<uint64_t, ColmapTwoViewGeometry>> ColmapDatabase::ReadTwoViewGeometries()
    const {
  Statement& s = stmts_->select_two_view_geometries;
  ScopedReset reset(&s);
  std::vector<std::pair<uint64_t, ColmapTwoViewGeometry>> out;
  while (s.Step()) {
    const uint64_t pair_id = static_cast<uint64_t>(s.ColumnInt64(0));
    const std::string what = path_ + ": two-view geometry of pair " + std::to_string(pair_id);
    ColmapTwoViewGeometry g;
    g.inlier_matches = ReadMatchesBlob(s, 1, what);
    g.config = static_cast<ColmapTwoViewConfig>(s.ColumnInt64(4));
    g.F = ReadFixedBlob<3, 3>(s, 5, what + " F");
    g.E = ReadFixedBlob<3, 3>(s, 6, what + " E");
    g.H = ReadFixedBlob<3, 3>(s, 7, what + " H");
    g.qvec = ReadFixedBlob<4, 1>(s, 8, what + " qvec");
    g.tvec = ReadFixedBlob<3, 1>(s, 9, what + " tvec");
    out.emplace_back(pair_id, std::move(g));
  }
  return out;
}

}  // namespace slamdb
