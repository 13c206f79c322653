#include "db/colmap_database.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <Eigen/Geometry>
#include <cstring>
#include <string>
#include <vector>

#include "db/database.h"
#include "db/db_test_util.h"
#include "util/check.h"

namespace slamdb {
namespace {

using test::TempPath;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

// A raw read-only connection, to check what is really stored.
class RawConnection {
 public:
  explicit RawConnection(const std::string& path) {
    EXPECT_EQ(sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  }
  ~RawConnection() { sqlite3_close(db_); }

  // First column of every row, as text.
  std::vector<std::string> Column(const std::string& sql) const {
    sqlite3_stmt* s = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db_, sql.c_str(), -1, &s, nullptr), SQLITE_OK) << sql;
    std::vector<std::string> out;
    while (sqlite3_step(s) == SQLITE_ROW) {
      const unsigned char* text = sqlite3_column_text(s, 0);
      out.emplace_back(text ? reinterpret_cast<const char*>(text) : "NULL");
    }
    sqlite3_finalize(s);
    return out;
  }

  // The blob of the first row.
  std::vector<uint8_t> Blob(const std::string& sql) const {
    sqlite3_stmt* s = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db_, sql.c_str(), -1, &s, nullptr), SQLITE_OK) << sql;
    std::vector<uint8_t> out;
    if (sqlite3_step(s) == SQLITE_ROW) {
      const auto* p = static_cast<const uint8_t*>(sqlite3_column_blob(s, 0));
      out.assign(p, p + sqlite3_column_bytes(s, 0));
    }
    sqlite3_finalize(s);
    return out;
  }

 private:
  sqlite3* db_ = nullptr;
};

template <typename T>
std::vector<T> Unpack(const std::vector<uint8_t>& bytes) {
  std::vector<T> out(bytes.size() / sizeof(T));
  std::memcpy(out.data(), bytes.data(), out.size() * sizeof(T));  // Little-endian host.
  return out;
}

// cam2_from_cam1 of two poses and its essential matrix [t]x R.
ColmapTwoViewGeometry GeometryOf(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) {
  ColmapTwoViewGeometry g;
  g.config = ColmapTwoViewConfig::kCalibrated;
  g.qvec = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
  g.tvec = t;
  Eigen::Matrix3d tx;
  tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  g.E = tx * q.toRotationMatrix();
  g.F = g.E;  // K = I.
  g.H << 1, 0.1, 5, 0, 1.2, -3, 0.001, 0, 1;
  g.inlier_matches = {{0, 5}, {3, 1}};
  return g;
}

TEST(ColmapPairIdTest, IsColmapsFormulaInEitherOrder) {
  EXPECT_EQ(ColmapPairId(1, 2), 2147483647ull + 2);
  EXPECT_EQ(ColmapPairId(2, 1), 2147483647ull + 2);
  EXPECT_EQ(ColmapPairId(7, 300), 2147483647ull * 7 + 300);
  EXPECT_EQ(ColmapImagePair(ColmapPairId(300, 7)), std::make_pair(7u, 300u));
  EXPECT_EQ(ColmapImagePair(ColmapPairId(2147483646, 1)), std::make_pair(1u, 2147483646u));
}

TEST(ColmapDatabaseTest, CreatesColmaps38Schema) {
  TempPath path("colmap_schema");
  { ColmapDatabase db(path.path(), ColmapDatabase::Mode::kCreate); }
  RawConnection raw(path.path());
  EXPECT_THAT(raw.Column("PRAGMA user_version"), ElementsAre("3800"));
  // The file is complete without side files (rollback journal, not WAL).
  EXPECT_THAT(raw.Column("PRAGMA journal_mode"), ElementsAre("delete"));
  EXPECT_THAT(raw.Column("SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT "
                         "LIKE 'sqlite_%' ORDER BY name"),
              ElementsAre("cameras", "descriptors", "images", "keypoints", "matches",
                          "two_view_geometries"));
  EXPECT_THAT(raw.Column("SELECT name FROM pragma_table_info('cameras')"),
              ElementsAre("camera_id", "model", "width", "height", "params", "prior_focal_length"));
  EXPECT_THAT(raw.Column("SELECT name FROM pragma_table_info('images')"),
              ElementsAre("image_id", "name", "camera_id", "prior_qw", "prior_qx", "prior_qy",
                          "prior_qz", "prior_tx", "prior_ty", "prior_tz"));
  for (const char* table : {"keypoints", "descriptors"}) {
    EXPECT_THAT(raw.Column(std::string("SELECT name FROM pragma_table_info('") + table + "')"),
                ElementsAre("image_id", "rows", "cols", "data"));
  }
  EXPECT_THAT(raw.Column("SELECT name FROM pragma_table_info('matches')"),
              ElementsAre("pair_id", "rows", "cols", "data"));
  EXPECT_THAT(
      raw.Column("SELECT name FROM pragma_table_info('two_view_geometries')"),
      ElementsAre("pair_id", "rows", "cols", "data", "config", "F", "E", "H", "qvec", "tvec"));
  EXPECT_THAT(raw.Column("SELECT name FROM sqlite_master WHERE type = 'index' AND sql IS NOT "
                         "NULL"),
              ElementsAre("index_name"));
}

TEST(ColmapDatabaseTest, WritesColmapBlobLayouts) {
  TempPath path("colmap_blobs");
  const ColmapTwoViewGeometry geometry = GeometryOf(
      Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d(0.1, 1, 0).normalized())),
      Eigen::Vector3d(0.6, 0, 0.8));
  {
    ColmapDatabase db(path.path(), ColmapDatabase::Mode::kCreate);
    ColmapDatabase::Transaction txn(&db);
    db.WriteCamera({1, 4, 752, 480, {420.5, 420.6, 355.7, 250.8, -0.3, 0.08, 0.001, -0.002}, true});
    db.WriteImage({1, "images/a.png", 1});
    db.WriteImage({2, "images/b.png", 1});
    db.WriteKeypoints(1, {{10.5f, 20.5f, 1.2f, -0.5f, 0.5f, 1.2f}, {0.5f, 0.5f, 1, 0, 0, 1}});
    db.WriteKeypoints(2, {});
    db.WriteDescriptors(1, 2, 3, {1, 2, 3, 4, 5, 6});
    // Given from the larger id: stored from the smaller one, columns swapped.
    db.WriteMatches(2, 1, {{7, 0}, {9, 1}});
    db.WriteTwoViewGeometry(1, 2, geometry);
    txn.Commit();
  }
  RawConnection raw(path.path());
  EXPECT_THAT(raw.Column("SELECT model || ' ' || width || ' ' || height || ' ' || "
                         "prior_focal_length FROM cameras"),
              ElementsAre("4 752 480 1"));
  EXPECT_THAT(Unpack<double>(raw.Blob("SELECT params FROM cameras")),
              ElementsAre(420.5, 420.6, 355.7, 250.8, -0.3, 0.08, 0.001, -0.002));
  EXPECT_THAT(raw.Column("SELECT image_id || ' ' || name || ' ' || camera_id || ' ' || "
                         "coalesce(prior_qw, 'NULL') FROM images ORDER BY image_id"),
              ElementsAre("1 images/a.png 1 NULL", "2 images/b.png 1 NULL"));
  EXPECT_THAT(raw.Column("SELECT rows || 'x' || cols FROM keypoints ORDER BY image_id"),
              ElementsAre("2x6", "0x6"));
  EXPECT_THAT(Unpack<float>(raw.Blob("SELECT data FROM keypoints WHERE image_id = 1")),
              ElementsAre(10.5f, 20.5f, 1.2f, -0.5f, 0.5f, 1.2f, 0.5f, 0.5f, 1, 0, 0, 1));
  EXPECT_THAT(raw.Column("SELECT rows || 'x' || cols || ' ' || hex(data) FROM descriptors"),
              ElementsAre("2x3 010203040506"));
  EXPECT_THAT(raw.Column("SELECT pair_id || ' ' || rows || 'x' || cols FROM matches"),
              ElementsAre("2147483649 2x2"));
  EXPECT_THAT(Unpack<uint32_t>(raw.Blob("SELECT data FROM matches")), ElementsAre(0, 7, 1, 9));
  EXPECT_THAT(raw.Column("SELECT pair_id || ' ' || rows || 'x' || cols || ' ' || config FROM "
                         "two_view_geometries"),
              ElementsAre("2147483649 2x2 2"));
  EXPECT_THAT(Unpack<uint32_t>(raw.Blob("SELECT data FROM two_view_geometries")),
              ElementsAre(0, 5, 3, 1));
  // F, E, H row-major, as COLMAP 3.8 writes them.
  const std::vector<double> h = Unpack<double>(raw.Blob("SELECT H FROM two_view_geometries"));
  EXPECT_THAT(h, ElementsAre(1, 0.1, 5, 0, 1.2, -3, 0.001, 0, 1));
  const std::vector<double> e = Unpack<double>(raw.Blob("SELECT E FROM two_view_geometries"));
  ASSERT_EQ(e.size(), 9u);
  for (int i = 0; i < 9; ++i) EXPECT_EQ(e[i], geometry.E(i / 3, i % 3));
  EXPECT_THAT(Unpack<double>(raw.Blob("SELECT qvec FROM two_view_geometries")),
              ElementsAre(geometry.qvec(0), geometry.qvec(1), geometry.qvec(2), geometry.qvec(3)));
  EXPECT_THAT(Unpack<double>(raw.Blob("SELECT tvec FROM two_view_geometries")),
              ElementsAre(0.6, 0, 0.8));

  // And the reading side gives back what was written.
  const ColmapDatabase db(path.path(), ColmapDatabase::Mode::kReadOnly);
  const std::vector<ColmapCameraRow> cameras = db.ReadCameras();
  ASSERT_EQ(cameras.size(), 1u);
  EXPECT_EQ(cameras[0].model_id, 4);
  EXPECT_EQ(cameras[0].params.size(), 8u);
  ASSERT_EQ(db.ReadImages().size(), 2u);
  EXPECT_EQ(db.ReadImages()[1].name, "images/b.png");
  ASSERT_EQ(db.ReadKeypoints(1).size(), 2u);
  EXPECT_EQ(db.ReadKeypoints(1)[0].x, 10.5f);
  EXPECT_EQ(db.ReadKeypoints(1)[0].a12, -0.5f);
  EXPECT_TRUE(db.ReadKeypoints(2).empty());
  const auto matches = db.ReadMatches();
  ASSERT_EQ(matches.size(), 1u);
  EXPECT_THAT(matches[0].second, ElementsAre(ColmapMatch(0, 7), ColmapMatch(1, 9)));
  const auto geometries = db.ReadTwoViewGeometries();
  ASSERT_EQ(geometries.size(), 1u);
  EXPECT_EQ(geometries[0].second.config, ColmapTwoViewConfig::kCalibrated);
  EXPECT_EQ(geometries[0].second.E, geometry.E);
  EXPECT_EQ(geometries[0].second.H, geometry.H);
  EXPECT_EQ(geometries[0].second.inlier_matches, geometry.inlier_matches);
}

TEST(ColmapDatabaseTest, GeometryGivenFromTheLargerIdIsStoredSwapped) {
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1, -0.1).normalized()));
  const Eigen::Vector3d t(0.5, -0.2, 0.84);
  const ColmapTwoViewGeometry g21 = GeometryOf(q, t);  // cam1_from_cam2 really.
  const ColmapTwoViewGeometry g12 = g21.Swapped();
  // A point seen by both: x2^T E x1 = 0 holds for the swapped E as well.
  const Eigen::Vector3d p2(0.3, -0.4, 4.0);
  const Eigen::Vector3d p1 = q * p2 + t;  // g21 maps camera 2 into camera 1.
  EXPECT_NEAR(p1.transpose() * g21.E * p2, 0, 1e-12);
  EXPECT_NEAR(p2.transpose() * g12.E * p1, 0, 1e-12);
  // The swapped pose maps camera 1 into camera 2.
  const Eigen::Quaterniond q12(g12.qvec(0), g12.qvec(1), g12.qvec(2), g12.qvec(3));
  EXPECT_LT((q12 * p1 + g12.tvec - p2).norm(), 1e-12);
  EXPECT_LT((g12.H * g21.H - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_THAT(g12.inlier_matches, ElementsAre(ColmapMatch(5, 0), ColmapMatch(1, 3)));
  // Unknown parts stay zero.
  const ColmapTwoViewGeometry unknown = ColmapTwoViewGeometry().Swapped();
  EXPECT_TRUE(unknown.qvec.isZero(0));
  EXPECT_TRUE(unknown.H.isZero(0));

  TempPath path("colmap_swap");
  {
    ColmapDatabase db(path.path(), ColmapDatabase::Mode::kCreate);
    db.WriteCamera({1, 1, 640, 480, {500, 500, 320, 240}, true});
    db.WriteImage({1, "a.png", 1});
    db.WriteImage({2, "b.png", 1});
    db.WriteTwoViewGeometry(2, 1, g21);
  }
  const ColmapDatabase db(path.path(), ColmapDatabase::Mode::kReadOnly);
  const ColmapTwoViewGeometry stored = db.ReadTwoViewGeometries().at(0).second;
  EXPECT_EQ(stored.inlier_matches, g12.inlier_matches);
  EXPECT_EQ(stored.E, g12.E);
  EXPECT_EQ(stored.qvec, g12.qvec);
}

TEST(ColmapDatabaseTest, ErrorsNameTheFile) {
  TempPath path("colmap_errors");
  {
    ColmapDatabase db(path.path(), ColmapDatabase::Mode::kCreate);
    db.WriteCamera({1, 1, 640, 480, {500, 500, 320, 240}, true});
    db.WriteImage({1, "a.png", 1});
    // COLMAP's UNIQUE name and the foreign key to cameras are enforced.
    EXPECT_THROW(db.WriteImage({2, "a.png", 1}), CheckError);
    EXPECT_THROW(db.WriteImage({3, "c.png", 9}), CheckError);
    EXPECT_THROW(db.WriteMatches(1, 1, {}), CheckError);
  }
  try {
    ColmapDatabase again(path.path(), ColmapDatabase::Mode::kCreate);
    ADD_FAILURE() << "an existing file was opened for creation";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path.path() + ": already exists"));
  }
  TempPath slamdb_path("colmap_not_colmap");
  { Database slamdb(slamdb_path.path(), Database::Mode::kCreate); }
  try {
    ColmapDatabase not_colmap(slamdb_path.path(), ColmapDatabase::Mode::kReadOnly);
    ADD_FAILURE() << "a slamdb database was read as a COLMAP one";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(slamdb_path.path() + ": not a COLMAP database"));
  }
  try {
    ColmapDatabase missing(path.path() + ".missing", ColmapDatabase::Mode::kReadOnly);
    ADD_FAILURE() << "a missing file was opened";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(": no such file"));
  }
}

}  // namespace
}  // namespace slamdb
