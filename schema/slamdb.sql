-- slamdb database schema, version 7 (PRAGMA user_version = 7).
--
-- One database holds one slamdb run: the frame ledger (one row per input
-- frame, tracked or not), the map (map points, observations, keyframes) and
-- the events of the run. `slamdb_run --map BASE.db` starts its database as a
-- copy of BASE.db and adds its run after BASE's runs (frame ids go on after
-- theirs), so the loaded map's keyframes, points and observations keep their
-- rows; the views below and slamdb's tools show the last run. Poses are cam_from_world: a world point X maps to
-- the camera frame as R(q) X + t, q = (qw, qx, qy, qz) a unit quaternion.
-- When the active map is recognized in an older map, it is merged into that
-- one (map_merges): its frames and points move there, in that map's world.
--
-- Blob layouts (little-endian, packed, no header):
--   frame_features.keypoints   num_keypoints x 6 float32:
--                              u, v        undistorted pixel (ideal pinhole K)
--                              raw_u, raw_v pixel as detected in the image
--                                          (pixel-centre convention: the
--                                          centre of the top-left pixel is 0,0)
--                              angle_deg   ORB orientation in [0, 360)
--                              octave      pyramid level (integer-valued)
--   frame_features.descriptors num_keypoints x 32 uint8 (ORB, 256 bits each),
--                              row i belongs to keypoint i
--   frame_matches.pairs        num_pairs x 2 int32: (keypoint index in
--                              frame_id, keypoint index in other_frame_id)
--   frame_point_matches.pairs  num_pairs x (int32 keypoint index, int64
--                              point_id): 12 bytes per pair
--   map_points.descriptor      32 uint8, the point's representative ORB
--
-- A schema change bumps user_version; slamdb refuses to open a database of
-- another version (no silent migration).

PRAGMA user_version = 7;

-- Lookup tables: the codes the columns below may hold, with what they mean.
CREATE TABLE frame_statuses (
  code        TEXT PRIMARY KEY,
  description TEXT NOT NULL
) WITHOUT ROWID;
INSERT INTO frame_statuses VALUES
  ('tracked',       'pose determined online, when the frame was processed'),
  ('recovered',     'no online pose; registered later by the recovery worker'),
  ('lost',          'no pose (yet): tracking or initialization failed'),
  ('unrecoverable', 'no pose: the recovery worker tried and gave up');

CREATE TABLE failure_reasons (
  code        TEXT PRIMARY KEY,
  description TEXT NOT NULL
) WITHOUT ROWID;
INSERT INTO failure_reasons VALUES
  ('not_initialized',       'no map existed yet and the initializer did not run on it'),
  ('no_parallax',           'initializer: too little parallax (standby or pure rotation)'),
  ('too_few_features',      'too few keypoints extracted'),
  ('too_few_matches',       'too few matches to the reference frame or the map'),
  ('tracking_failed',       'pose optimization rejected the frame (too few inliers)'),
  ('relocalization_failed', 'lost; relocalization found no pose'),
  ('unreadable_image',      'the image file could not be read or decoded'),
  ('pnp_failed',            'recovery: PnP did not reach the error tolerance');

CREATE TABLE event_types (
  code        TEXT PRIMARY KEY,
  description TEXT NOT NULL
) WITHOUT ROWID;
INSERT INTO event_types VALUES
  ('init',           'first map initialized'),
  ('reinit',         'a new map initialized after relocalization kept failing'),
  ('relocalization', 'tracking regained in an existing map'),
  ('lost',           'tracking lost'),
  ('recovery_start', 'recovery worker started on a range of untracked frames'),
  ('recovery_end',   'recovery worker finished that range'),
  ('resume',         'a stopped run was resumed'),
  ('map_loaded',     'a map of an earlier run was loaded to localize in (slamdb_run --map)'),
  ('loop',           'loop detected: a new keyframe sees an older keyframe of its map again (place recognition, Sim(3) verified); the detail says whether it was corrected'),
  ('merge',          'maps merged: a keyframe of the active map was recognized in an older map (place recognition, Sim(3) verified); the active map moved into it');

-- The run: program version and the configuration used (YAML text).
CREATE TABLE runs (
  run_id          INTEGER PRIMARY KEY,
  program_version TEXT NOT NULL,
  started_at      TEXT NOT NULL,         -- ISO 8601, UTC
  dataset_path    TEXT,
  command_line    TEXT,
  config_yaml     TEXT NOT NULL,
  -- ISO 8601 UTC when the run wrote its last frame and final poses; NULL
  -- while it runs, and after a crash or a stop (slamdb_run --resume goes on).
  finished_at     TEXT
);

CREATE TABLE cameras (
  camera_id INTEGER PRIMARY KEY,
  -- COLMAP's model names; OPENCV_FISHEYE is Kannala-Brandt (k1 k2 k3 k4).
  model     TEXT NOT NULL CHECK (model IN ('PINHOLE', 'OPENCV', 'FULL_OPENCV',
                                           'OPENCV_FISHEYE')),
  width     INTEGER NOT NULL CHECK (width > 0),
  height    INTEGER NOT NULL CHECK (height > 0),
  fx REAL NOT NULL CHECK (fx > 0),
  fy REAL NOT NULL CHECK (fy > 0),
  cx REAL NOT NULL,
  cy REAL NOT NULL,
  k1 REAL NOT NULL DEFAULT 0,
  k2 REAL NOT NULL DEFAULT 0,
  p1 REAL NOT NULL DEFAULT 0,
  p2 REAL NOT NULL DEFAULT 0,
  k3 REAL NOT NULL DEFAULT 0,
  k4 REAL NOT NULL DEFAULT 0  -- OPENCV_FISHEYE only (version 7)
);

-- One map per (re)initialization (multi-map, as ORB-SLAM3's Atlas).
CREATE TABLE maps (
  map_id           INTEGER PRIMARY KEY,
  run_id           INTEGER NOT NULL REFERENCES runs(run_id),
  created_frame_id INTEGER NOT NULL,
  reason           TEXT NOT NULL CHECK (reason IN ('init', 'reinit', 'resume', 'loaded'))
);

-- The frame ledger: one row per input frame, inserted once when the frame is
-- processed, updated when it is recovered.
CREATE TABLE frames (
  frame_id     INTEGER PRIMARY KEY,      -- input index, 0-based (after --map:
                                         -- + the first id of the run)
  run_id       INTEGER NOT NULL REFERENCES runs(run_id),
  camera_id    INTEGER NOT NULL REFERENCES cameras(camera_id),
  timestamp    REAL NOT NULL,            -- seconds
  image_path   TEXT NOT NULL,            -- relative to the dataset folder;
                                         -- NAME#N: frame N (from 0) of video NAME
  status       TEXT NOT NULL REFERENCES frame_statuses(code),
  reason       TEXT REFERENCES failure_reasons(code),  -- NULL when tracked/recovered
  -- Why the tracker lost the frame: its reason while lost, kept when the
  -- recovery worker recovers it or gives up (reason then says why); NULL for
  -- frames the tracker tracked (and for frames written as recovered).
  lost_reason  TEXT REFERENCES failure_reasons(code),
  map_id       INTEGER REFERENCES maps(map_id),
  -- Rough pose: the prediction used for matching (NULL when none existed).
  rough_qw REAL, rough_qx REAL, rough_qy REAL, rough_qz REAL,
  rough_tx REAL, rough_ty REAL, rough_tz REAL,
  -- Final pose (NULL when the frame has no pose).
  qw REAL, qx REAL, qy REAL, qz REAL,
  tx REAL, ty REAL, tz REAL,
  num_keypoints      INTEGER NOT NULL DEFAULT 0,
  num_matched_points INTEGER NOT NULL DEFAULT 0,
  track_ms     REAL,                     -- time the tracker spent on the frame
  extract_ms   REAL,                     -- feature extraction part of track_ms
  recover_ms   REAL,                     -- time the recovery worker spent on it
  is_keyframe  INTEGER NOT NULL DEFAULT 0 CHECK (is_keyframe IN (0, 1)),
  -- The keyframe the tracker related this frame to (NULL when none); a
  -- non-keyframe's final pose follows that keyframe's after bundle adjustment.
  reference_keyframe_id INTEGER,
  CHECK ((qw IS NULL) = (status IN ('lost', 'unrecoverable'))),
  CHECK ((reason IS NULL) = (status IN ('tracked', 'recovered'))),
  CHECK (status <> 'tracked' OR lost_reason IS NULL)
);
CREATE INDEX frames_by_status ON frames(status, frame_id);
CREATE INDEX frames_by_map ON frames(map_id, frame_id);

-- Feature payloads, one row per frame (layouts above).
CREATE TABLE frame_features (
  frame_id      INTEGER PRIMARY KEY REFERENCES frames(frame_id),
  num_keypoints INTEGER NOT NULL,
  keypoints     BLOB NOT NULL,
  descriptors   BLOB NOT NULL,
  CHECK (length(keypoints) = 24 * num_keypoints),
  CHECK (length(descriptors) = 32 * num_keypoints)
);

-- 2D-2D matches the frame found (to its reference frame or keyframe).
CREATE TABLE frame_matches (
  frame_id       INTEGER NOT NULL REFERENCES frames(frame_id),
  other_frame_id INTEGER NOT NULL,
  kind           TEXT NOT NULL CHECK (kind IN ('reference', 'keyframe', 'recovery')),
  num_pairs      INTEGER NOT NULL,
  pairs          BLOB NOT NULL,
  CHECK (length(pairs) = 8 * num_pairs),
  PRIMARY KEY (frame_id, other_frame_id, kind)
) WITHOUT ROWID;

-- 2D-3D matches the frame found (accepted or not), as tried by the tracker;
-- for a recovered frame, the recovery worker's inlier matches.
CREATE TABLE frame_point_matches (
  frame_id  INTEGER PRIMARY KEY REFERENCES frames(frame_id),
  num_pairs INTEGER NOT NULL,
  pairs     BLOB NOT NULL,
  CHECK (length(pairs) = 12 * num_pairs)
);

CREATE TABLE map_points (
  point_id         INTEGER PRIMARY KEY,
  map_id           INTEGER NOT NULL REFERENCES maps(map_id),
  x REAL NOT NULL, y REAL NOT NULL, z REAL NOT NULL,   -- world frame
  origin           TEXT NOT NULL CHECK (origin IN ('tracking', 'recovery')),
  created_frame_id INTEGER NOT NULL,
  descriptor       BLOB CHECK (descriptor IS NULL OR length(descriptor) = 32),
  culled           INTEGER NOT NULL DEFAULT 0 CHECK (culled IN (0, 1))
);
CREATE INDEX map_points_by_map ON map_points(map_id);

-- Inlier observations: keypoint keypoint_idx of frame_id sees point_id.
CREATE TABLE observations (
  point_id     INTEGER NOT NULL REFERENCES map_points(point_id),
  frame_id     INTEGER NOT NULL REFERENCES frames(frame_id),
  keypoint_idx INTEGER NOT NULL,
  PRIMARY KEY (point_id, frame_id)
) WITHOUT ROWID;
CREATE INDEX observations_by_frame ON observations(frame_id);

CREATE TABLE events (
  event_id  INTEGER PRIMARY KEY,
  run_id    INTEGER NOT NULL REFERENCES runs(run_id),
  type      TEXT NOT NULL REFERENCES event_types(code),
  frame_id  INTEGER,
  map_id    INTEGER,
  detail    TEXT
);
CREATE INDEX events_by_frame ON events(frame_id);

-- Map merges (ORB-SLAM3's Atlas): keyframe frame_id of map from_map_id
-- recognized keyframe into_keyframe_id of the older map into_map_id, and all
-- of from_map_id moved into into_map_id through the Sim(3) into_from_from,
-- x_into = scale R(q) x_from + t. The same write moves the rows: frames and
-- map_points of from_map_id get map_id = into_map_id, point positions become
-- into_from_from * x, and the poses (rough and final, where not NULL) become
-- the cam_from_world of into_map_id's world (R' = R R(q)^-1,
-- t' = scale t - R' (tx, ty, tz): camera coordinates in into_map_id's scale).
-- The maps row of from_map_id stays (the history), as do its events.
CREATE TABLE map_merges (
  merge_id         INTEGER PRIMARY KEY,
  run_id           INTEGER NOT NULL REFERENCES runs(run_id),
  -- A map is merged away at most once.
  from_map_id      INTEGER NOT NULL UNIQUE REFERENCES maps(map_id),
  into_map_id      INTEGER NOT NULL REFERENCES maps(map_id),
  frame_id         INTEGER NOT NULL,     -- the keyframe of from_map_id
  into_keyframe_id INTEGER NOT NULL,     -- the keyframe of into_map_id it saw
  scale REAL NOT NULL CHECK (scale > 0),
  qw REAL NOT NULL, qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL,
  tx REAL NOT NULL, ty REAL NOT NULL, tz REAL NOT NULL,
  num_inliers      INTEGER NOT NULL CHECK (num_inliers >= 0),  -- Sim(3) inliers
  CHECK (from_map_id <> into_map_id)
);

-- Views for users of the sqlite3 CLI (of the last run, see above).

-- Frames without a pose, with why.
CREATE VIEW lost_frames AS
  SELECT frame_id, timestamp, image_path, status, reason, lost_reason, map_id,
         num_keypoints, num_matched_points, track_ms
  FROM frames WHERE status IN ('lost', 'unrecoverable')
    AND run_id = (SELECT max(run_id) FROM runs) ORDER BY frame_id;

-- Frames brought back by the recovery worker, with the change from the rough
-- pose (translation distance in map units, NULL without a rough pose).
CREATE VIEW recovered_frames AS
  SELECT frame_id, timestamp, image_path, lost_reason, map_id, recover_ms, is_keyframe,
         num_matched_points,
         CASE WHEN rough_qw IS NULL THEN NULL ELSE
           sqrt((rough_tx - tx) * (rough_tx - tx) + (rough_ty - ty) * (rough_ty - ty) +
                (rough_tz - tz) * (rough_tz - tz)) END AS rough_translation_change
  FROM frames WHERE status = 'recovered'
    AND run_id = (SELECT max(run_id) FROM runs) ORDER BY frame_id;

CREATE VIEW frame_status_counts AS
  SELECT map_id, status, count(*) AS frames
  FROM frames WHERE run_id = (SELECT max(run_id) FROM runs)
  GROUP BY map_id, status ORDER BY map_id, status;

-- Trajectory completeness (TCR) as defined by Dou et al. 2024: online =
-- frames with a pose determined when processed / input frames; overall adds
-- the recovered frames.
CREATE VIEW completeness AS
  SELECT count(*) AS frames,
         sum(status = 'tracked') AS tracked,
         sum(status = 'recovered') AS recovered,
         sum(status IN ('lost', 'unrecoverable')) AS untracked,
         CASE WHEN count(*) = 0 THEN NULL
              ELSE 1.0 * sum(status = 'tracked') / count(*) END AS online_tcr,
         CASE WHEN count(*) = 0 THEN NULL
              ELSE 1.0 * sum(status IN ('tracked', 'recovered')) / count(*) END AS overall_tcr
  FROM frames WHERE run_id = (SELECT max(run_id) FROM runs);

-- The maps the last run ends with: the maps it made, and the map it loaded
-- (slamdb_run --map), except those merged into another; with the last run's
-- frames in each (all, posed, keyframes). count(*) is the number of maps at
-- the end of the run.
CREATE VIEW maps_at_end AS
  SELECT m.map_id, m.created_frame_id, m.reason,
         count(f.frame_id) AS frames,
         count(f.qw) AS posed_frames,
         coalesce(sum(f.is_keyframe), 0) AS keyframes
  FROM maps m LEFT JOIN frames f
    ON f.map_id = m.map_id AND f.run_id = (SELECT max(run_id) FROM runs)
  WHERE (m.run_id = (SELECT max(run_id) FROM runs)
         OR m.map_id IN (SELECT map_id FROM events WHERE type = 'map_loaded'
                           AND run_id = (SELECT max(run_id) FROM runs)))
    AND m.map_id NOT IN (SELECT from_map_id FROM map_merges)
  GROUP BY m.map_id ORDER BY m.map_id;
