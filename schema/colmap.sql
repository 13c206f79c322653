-- COLMAP 3.8's database.db schema, as `colmap database_creator` (COLMAP 3.8)
-- makes it: the tables, columns and constraints COLMAP reads. slamdb writes
-- this file only for export (slamdb_export_colmap, src/db/colmap_database.h);
-- COLMAP opens it with CREATE TABLE IF NOT EXISTS and finds nothing to change.
-- PRAGMA user_version = 3800 is what COLMAP 3.8 stamps its databases with.
--
-- Ids: camera_id and image_id start at 1; pair_id = 2147483647 * id1 + id2
-- with id1 < id2 (image_id < 2147483647).
--
-- Blob layouts (little-endian, packed, row-major, no header; rows and cols
-- give the matrix size):
--   cameras.params            double[num_params] in the model's order, e.g.
--                             PINHOLE (model 1): fx, fy, cx, cy;
--                             OPENCV (4): fx, fy, cx, cy, k1, k2, p1, p2;
--                             FULL_OPENCV (6): ... p2, k3, k4, k5, k6
--   keypoints.data            rows x 6 float32: x, y, a11, a12, a21, a22
--                             (COLMAP also reads 2 or 4 columns). Pixel
--                             convention: (0, 0) is the top-left corner of
--                             the top-left pixel, whose centre is (0.5, 0.5)
--   descriptors.data          rows x cols uint8 (128 for COLMAP's SIFT)
--   matches.data,             rows x 2 uint32: (point2D index in image id1,
--   two_view_geometries.data  point2D index in image id2)
--   two_view_geometries.F/E/H 3 x 3 double, row-major; all zero when unknown
--   two_view_geometries.qvec  4 double (w, x, y, z) of cam2_from_cam1
--   two_view_geometries.tvec  3 double of cam2_from_cam1 (zero: unknown)
--   two_view_geometries.config  TwoViewGeometry::ConfigurationType: 0
--                             undefined, 1 degenerate, 2 calibrated (E), 3
--                             uncalibrated (F), 4 planar, 5 panoramic, 6
--                             planar or panoramic, 7 watermark, 8 multiple

PRAGMA user_version = 3800;

CREATE TABLE cameras (
  camera_id          INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL,
  model              INTEGER NOT NULL,
  width              INTEGER NOT NULL,
  height             INTEGER NOT NULL,
  params             BLOB,
  prior_focal_length INTEGER NOT NULL
);

CREATE TABLE images (
  image_id  INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL,
  name      TEXT NOT NULL UNIQUE,
  camera_id INTEGER NOT NULL,
  prior_qw  REAL,
  prior_qx  REAL,
  prior_qy  REAL,
  prior_qz  REAL,
  prior_tx  REAL,
  prior_ty  REAL,
  prior_tz  REAL,
  CONSTRAINT image_id_check CHECK(image_id >= 0 and image_id < 2147483647),
  FOREIGN KEY(camera_id) REFERENCES cameras(camera_id)
);
CREATE UNIQUE INDEX index_name ON images(name);

CREATE TABLE keypoints (
  image_id INTEGER PRIMARY KEY NOT NULL,
  rows     INTEGER NOT NULL,
  cols     INTEGER NOT NULL,
  data     BLOB,
  FOREIGN KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE
);

CREATE TABLE descriptors (
  image_id INTEGER PRIMARY KEY NOT NULL,
  rows     INTEGER NOT NULL,
  cols     INTEGER NOT NULL,
  data     BLOB,
  FOREIGN KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE
);

CREATE TABLE matches (
  pair_id INTEGER PRIMARY KEY NOT NULL,
  rows    INTEGER NOT NULL,
  cols    INTEGER NOT NULL,
  data    BLOB
);

CREATE TABLE two_view_geometries (
  pair_id INTEGER PRIMARY KEY NOT NULL,
  rows    INTEGER NOT NULL,
  cols    INTEGER NOT NULL,
  data    BLOB,
  config  INTEGER NOT NULL,
  F       BLOB,
  E       BLOB,
  H       BLOB,
  qvec    BLOB,
  tvec    BLOB
);
