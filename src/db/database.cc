#include "db/database.h"

#include <unistd.h>

#include <filesystem>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <set>

#include "db/blob.h"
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

// Every table and view of the schema; an existing file must have all of them.
constexpr const char* kSchemaObjects[] = {
    "frame_statuses", "failure_reasons", "event_types", "runs", "cameras",
    "maps", "frames", "frame_features", "frame_matches", "frame_point_matches",
    "map_points", "observations", "events", "map_merges", "lost_frames",
    "recovered_frames", "frame_status_counts", "completeness", "maps_at_end"};

// The frames columns every frame read selects, in this order.
#define SLAMDB_FRAME_COLUMNS                                                 \
  "frame_id, camera_id, timestamp, image_path, status, reason, map_id, "     \
  "rough_qw, rough_qx, rough_qy, rough_qz, rough_tx, rough_ty, rough_tz, "   \
  "qw, qx, qy, qz, tx, ty, tz, num_keypoints, num_matched_points, track_ms, " \
  "extract_ms, recover_ms, is_keyframe, reference_keyframe_id, lost_reason"

std::string UtcNowIso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof(buffer), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}

bool HasPose(FrameStatus status) {
  return status == FrameStatus::kTracked || status == FrameStatus::kRecovered;
}

void BindOptionalId(Statement* s, int i, int64_t id, int64_t invalid) {
  if (id == invalid) {
    s->BindNull(i);
  } else {
    s->BindInt64(i, id);
  }
}

void BindOptionalText(Statement* s, int i, const std::string& text) {
  if (text.empty()) {
    s->BindNull(i);
  } else {
    s->BindText(i, text);
  }
}

// Binds qw, qx, qy, qz, tx, ty, tz to parameters first .. first + 6.
void BindPose(Statement* s, int first, const std::optional<Rigid3d>& pose) {
  if (!pose) {
    for (int i = 0; i < 7; ++i) s->BindNull(first + i);
    return;
  }
  const Eigen::Quaterniond& q = pose->rotation;
  const double values[7] = {q.w(), q.x(), q.y(), q.z(), pose->translation.x(),
                            pose->translation.y(), pose->translation.z()};
  for (int i = 0; i < 7; ++i) s->BindDouble(first + i, values[i]);
}

std::optional<double> OptionalDouble(const Statement& s, int col) {
  if (s.IsNull(col)) return std::nullopt;
  return s.ColumnDouble(col);
}

int64_t OptionalId(const Statement& s, int col, int64_t invalid) {
  return s.IsNull(col) ? invalid : s.ColumnInt64(col);
}

// Rows per statement of the multi-row writes (WriteObservations,
// WriteMapPoints): one statement step per row cost more than the row.
constexpr int kRowsPerInsert = 32;

// "(?1, ?2, ?3), (?4, ?5, ?6), ..." : `rows` groups of `columns` parameters.
std::string ValuesList(int rows, int columns) {
  std::string values;
  for (int r = 0; r < rows; ++r) {
    values += r ? ", (" : "(";
    for (int c = 0; c < columns; ++c) {
      values += (c ? ", ?" : "?") + std::to_string(r * columns + c + 1);
    }
    values += ")";
  }
  return values;
}

std::string UpsertPointsSql(int rows) {
  return "INSERT INTO map_points (point_id, map_id, x, y, z, origin, created_frame_id, "
         "descriptor, culled) VALUES " +
         ValuesList(rows, 9) +
         " ON CONFLICT (point_id) DO UPDATE SET map_id = excluded.map_id, x = excluded.x, "
         "y = excluded.y, z = excluded.z, origin = excluded.origin, created_frame_id = "
         "excluded.created_frame_id, descriptor = excluded.descriptor, culled = "
         "excluded.culled";
}

std::string InsertObservationsSql(int rows) {
  return "INSERT OR REPLACE INTO observations (point_id, frame_id, keypoint_idx) VALUES " +
         ValuesList(rows, 3);
}

}  // namespace

// All statements of a connection, prepared once when it is opened.
struct Database::Statements {
  Statements(sqlite3* db, const std::string& path)
      : begin(db, path, "BEGIN"),
        begin_immediate(db, path, "BEGIN IMMEDIATE"),
        commit(db, path, "COMMIT"),
        rollback(db, path, "ROLLBACK"),

        insert_run(db, path,
                   "INSERT INTO runs (run_id, program_version, started_at, "
                   "dataset_path, command_line, config_yaml) "
                   "VALUES (?1, ?2, ?3, ?4, ?5, ?6)"),
        insert_camera(db, path,
                      "INSERT INTO cameras (model, width, height, fx, fy, cx, "
                      "cy, k1, k2, p1, p2, k3, k4) VALUES (?1, ?2, ?3, ?4, ?5, ?6, "
                      "?7, ?8, ?9, ?10, ?11, ?12, ?13)"),
        insert_map(db, path,
                   "INSERT INTO maps (map_id, run_id, created_frame_id, "
                   "reason) VALUES (?1, ?2, ?3, ?4)"),
        insert_frame(
            db, path,
            "INSERT INTO frames (" SLAMDB_FRAME_COLUMNS ", run_id) VALUES "
            "(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, "
            "?15, ?16, ?17, ?18, ?19, ?20, ?21, ?22, ?23, ?24, ?25, ?26, ?27, "
            "?28, ?29, ?30)"),
        insert_features(db, path,
                        "INSERT INTO frame_features (frame_id, num_keypoints, "
                        "keypoints, descriptors) VALUES (?1, ?2, ?3, ?4)"),
        insert_matches(db, path,
                       "INSERT INTO frame_matches (frame_id, other_frame_id, "
                       "kind, num_pairs, pairs) VALUES (?1, ?2, ?3, ?4, ?5)"),
        insert_point_matches(db, path,
                             "INSERT INTO frame_point_matches (frame_id, "
                             "num_pairs, pairs) VALUES (?1, ?2, ?3)"),
        update_recovered(
            db, path,
            "UPDATE frames SET status = 'recovered', reason = NULL, map_id = "
            "?2, qw = ?3, qx = ?4, qy = ?5, qz = ?6, tx = ?7, ty = ?8, tz = "
            "?9, recover_ms = ?10, is_keyframe = ?11 WHERE frame_id = ?1 AND "
            "status IN ('lost', 'unrecoverable')"),
        update_tracked(
            db, path,
            "UPDATE frames SET status = 'tracked', reason = NULL, lost_reason = NULL, map_id = "
            "?2, qw = ?3, qx = ?4, qy = ?5, qz = ?6, tx = ?7, ty = ?8, tz = "
            "?9, is_keyframe = ?10 WHERE frame_id = ?1 AND status = 'lost'"),
        replace_matches(db, path,
                        "INSERT OR REPLACE INTO frame_matches (frame_id, "
                        "other_frame_id, kind, num_pairs, pairs) VALUES (?1, "
                        "?2, ?3, ?4, ?5)"),
        update_point_matches(db, path,
                             "UPDATE frame_point_matches SET num_pairs = ?2, "
                             "pairs = ?3 WHERE frame_id = ?1"),
        mark_point_culled(db, path,
                          "UPDATE map_points SET culled = 1 WHERE point_id = ?1"),
        update_unrecoverable(
            db, path,
            "UPDATE frames SET status = 'unrecoverable', reason = ?2, "
            "recover_ms = ?3 WHERE frame_id = ?1 AND status IN ('lost', "
            "'unrecoverable')"),
        update_pose(db, path,
                    "UPDATE frames SET qw = ?2, qx = ?3, qy = ?4, qz = ?5, tx "
                    "= ?6, ty = ?7, tz = ?8 WHERE frame_id = ?1 AND status IN "
                    "('tracked', 'recovered')"),
        update_keyframe(db, path,
                        "UPDATE frames SET is_keyframe = ?2 WHERE frame_id = "
                        "?1"),
        update_matched_points(db, path,
                              "UPDATE frames SET num_matched_points = ?2 "
                              "WHERE frame_id = ?1"),
        upsert_point(db, path, UpsertPointsSql(1).c_str()),
        upsert_points(db, path, UpsertPointsSql(kRowsPerInsert).c_str()),
        insert_observation(db, path, InsertObservationsSql(1).c_str()),
        insert_observations(db, path, InsertObservationsSql(kRowsPerInsert).c_str()),
        delete_observation(db, path,
                           "DELETE FROM observations WHERE point_id = ?1 AND "
                           "frame_id = ?2"),
        delete_observations_of_frame(db, path,
                                     "DELETE FROM observations WHERE frame_id = ?1"),
        insert_event(db, path,
                     "INSERT INTO events (run_id, type, frame_id, map_id, "
                     "detail) VALUES (?1, ?2, ?3, ?4, ?5)"),
        insert_merge(db, path,
                     "INSERT INTO map_merges (run_id, from_map_id, into_map_id, "
                     "frame_id, into_keyframe_id, scale, qw, qx, qy, qz, tx, ty, "
                     "tz, num_inliers) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, "
                     "?9, ?10, ?11, ?12, ?13, ?14)"),
        select_merged_away(db, path,
                           "SELECT count(*) FROM map_merges WHERE from_map_id = ?1"),
        select_frames_of_map(db, path,
                             "SELECT " SLAMDB_FRAME_COLUMNS
                             ", run_id FROM frames WHERE map_id = ?1 ORDER BY "
                             "frame_id"),
        update_merged_frame(
            db, path,
            "UPDATE frames SET map_id = ?2, rough_qw = ?3, rough_qx = ?4, "
            "rough_qy = ?5, rough_qz = ?6, rough_tx = ?7, rough_ty = ?8, "
            "rough_tz = ?9, qw = ?10, qx = ?11, qy = ?12, qz = ?13, tx = ?14, "
            "ty = ?15, tz = ?16 WHERE frame_id = ?1"),
        select_point_positions_of_map(db, path,
                                      "SELECT point_id, x, y, z FROM map_points "
                                      "WHERE map_id = ?1 ORDER BY point_id"),
        update_merged_point(db, path,
                            "UPDATE map_points SET map_id = ?2, x = ?3, y = ?4, "
                            "z = ?5 WHERE point_id = ?1"),
        select_run(db, path,
                   "SELECT run_id, program_version, started_at, dataset_path, "
                   "command_line, config_yaml, finished_at FROM runs WHERE "
                   "run_id = ?1"),
        finish_run(db, path,
                   "UPDATE runs SET finished_at = ?2 WHERE run_id = ?1"),
        select_cameras(db, path,
                       "SELECT camera_id, width, height, fx, fy, cx, cy, k1, "
                       "k2, p1, p2, k3, k4, model FROM cameras ORDER BY camera_id"),
        select_maps(db, path,
                    "SELECT map_id, created_frame_id, reason FROM maps ORDER "
                    "BY map_id"),
        select_frames(db, path,
                      "SELECT " SLAMDB_FRAME_COLUMNS
                      ", run_id FROM frames WHERE ?1 IS NULL OR run_id = ?1 "
                      "ORDER BY frame_id"),
        select_frame(db, path,
                     "SELECT " SLAMDB_FRAME_COLUMNS
                     ", run_id FROM frames WHERE frame_id = ?1"),
        select_frames_with_status(db, path,
                                  "SELECT " SLAMDB_FRAME_COLUMNS
                                  ", run_id FROM frames WHERE run_id = ?5 AND "
                                  "status IN (?1, ?2, ?3, ?4) ORDER BY frame_id"),
        select_first_frame(db, path,
                           "SELECT coalesce((SELECT min(frame_id) FROM frames "
                           "WHERE run_id = ?1), (SELECT max(frame_id) + 1 FROM "
                           "frames), 0)"),
        select_last_run(db, path, "SELECT coalesce(max(run_id), 1) FROM runs"),
        select_features(db, path,
                        "SELECT num_keypoints, keypoints, descriptors FROM "
                        "frame_features WHERE frame_id = ?1"),
        select_matches(db, path,
                       "SELECT other_frame_id, kind, num_pairs, pairs FROM "
                       "frame_matches WHERE frame_id = ?1 ORDER BY "
                       "other_frame_id, kind"),
        select_point_matches(db, path,
                             "SELECT num_pairs, pairs FROM frame_point_matches "
                             "WHERE frame_id = ?1"),
        select_points(db, path,
                      "SELECT point_id, map_id, x, y, z, origin, "
                      "created_frame_id, descriptor, culled FROM map_points "
                      "WHERE ?1 IS NULL OR map_id = ?1 ORDER BY point_id"),
        select_observations(db, path,
                            "SELECT point_id, frame_id, keypoint_idx FROM "
                            "observations ORDER BY point_id, frame_id"),
        select_observations_of_frame(db, path,
                                     "SELECT point_id, frame_id, keypoint_idx "
                                     "FROM observations WHERE frame_id = ?1 "
                                     "ORDER BY point_id"),
        select_events(db, path,
                      "SELECT type, frame_id, map_id, detail FROM events "
                      "WHERE run_id = ?1 ORDER BY event_id"),
        select_merges(db, path,
                      "SELECT from_map_id, into_map_id, frame_id, "
                      "into_keyframe_id, scale, qw, qx, qy, qz, tx, ty, tz, "
                      "num_inliers FROM map_merges WHERE run_id = ?1 ORDER BY "
                      "merge_id"),
        select_maps_at_end(db, path,
                           "SELECT map_id, created_frame_id, reason, frames, "
                           "posed_frames, keyframes FROM maps_at_end ORDER BY "
                           "map_id"),
        select_completeness(db, path,
                            "SELECT frames, tracked, recovered, untracked, "
                            "online_tcr, overall_tcr FROM completeness"),
        integrity_check(db, path, "PRAGMA integrity_check") {}

  Statement begin;
  Statement begin_immediate;
  Statement commit;
  Statement rollback;
  Statement insert_run;
  Statement insert_camera;
  Statement insert_map;
  Statement insert_frame;
  Statement insert_features;
  Statement insert_matches;
  Statement insert_point_matches;
  Statement update_recovered;
  Statement update_tracked;
  Statement replace_matches;
  Statement update_point_matches;
  Statement mark_point_culled;
  Statement update_unrecoverable;
  Statement update_pose;
  Statement update_keyframe;
  Statement update_matched_points;
  Statement upsert_point;
  Statement upsert_points;  // kRowsPerInsert rows.
  Statement insert_observation;
  Statement insert_observations;  // kRowsPerInsert rows.
  Statement delete_observation;
  Statement delete_observations_of_frame;
  Statement insert_event;
  Statement insert_merge;
  Statement select_merged_away;
  Statement select_frames_of_map;
  Statement update_merged_frame;
  Statement select_point_positions_of_map;
  Statement update_merged_point;
  Statement select_run;
  Statement finish_run;
  Statement select_cameras;
  Statement select_maps;
  Statement select_frames;
  Statement select_frame;
  Statement select_frames_with_status;
  Statement select_first_frame;
  Statement select_last_run;
  Statement select_features;
  Statement select_matches;
  Statement select_point_matches;
  Statement select_points;
  Statement select_observations;
  Statement select_observations_of_frame;
  Statement select_events;
  Statement select_merges;
  Statement select_maps_at_end;
  Statement select_completeness;
  Statement integrity_check;

  // Every statement above (StatementProfiles).
  std::vector<const Statement*> All() const {
    return {&begin, &begin_immediate, &commit, &rollback, &insert_run, &insert_camera, &insert_map, &insert_frame,
            &insert_features, &insert_matches, &insert_point_matches, &update_recovered,
            &update_tracked, &replace_matches, &update_point_matches, &mark_point_culled,
            &update_unrecoverable, &update_pose, &update_keyframe, &update_matched_points,
            &upsert_point, &upsert_points, &insert_observation, &insert_observations,
            &delete_observation,
            &delete_observations_of_frame, &insert_event,
            &insert_merge, &select_merged_away, &select_frames_of_map, &update_merged_frame,
            &select_point_positions_of_map, &update_merged_point, &select_run, &finish_run,
            &select_cameras, &select_maps, &select_frames, &select_frame,
            &select_frames_with_status, &select_first_frame, &select_last_run,
            &select_features, &select_matches, &select_point_matches, &select_points,
            &select_observations, &select_observations_of_frame, &select_events,
            &select_merges, &select_maps_at_end, &select_completeness, &integrity_check};
  }
};

namespace {

// A maps row's reason code; InputError naming the file and the map.
MapReason ParseMapReason(const std::string& path, map_t map_id, const std::string& reason) {
  const std::optional<MapReason> parsed = MapReasonFromString(reason);
  if (!parsed) {
    throw InputError(path + ": map " + std::to_string(map_id) + ": unknown reason '" + reason +
                     "'");
  }
  return *parsed;
}

// Reads the SLAMDB_FRAME_COLUMNS of the current row.
FrameRow ReadFrameColumns(const Statement& s, const std::string& path) {
  FrameRow row;
  row.frame_id = s.ColumnInt64(0);
  const std::string what = path + ": frame " + std::to_string(row.frame_id);
  row.camera_id = s.ColumnInt64(1);
  row.timestamp = s.ColumnDouble(2);
  row.image_path = s.ColumnText(3);
  const std::string status = s.ColumnText(4);
  const std::optional<FrameStatus> parsed_status = FrameStatusFromString(status);
  if (!parsed_status) throw InputError(what + ": unknown status '" + status + "'");
  row.status = *parsed_status;
  if (!s.IsNull(5)) {
    const std::string reason = s.ColumnText(5);
    const std::optional<FailureReason> parsed = FailureReasonFromString(reason);
    if (!parsed || *parsed == FailureReason::kNone) {
      throw InputError(what + ": unknown reason '" + reason + "'");
    }
    row.reason = *parsed;
  }
  row.map_id = OptionalId(s, 6, kInvalidMapId);
  auto read_pose = [&](int first, const char* name) -> std::optional<Rigid3d> {
    int nulls = 0;
    for (int i = 0; i < 7; ++i) nulls += s.IsNull(first + i);
    if (nulls == 7) return std::nullopt;
    if (nulls != 0) throw InputError(what + ": " + name + " pose is partly NULL");
    // Assigned, not normalized, so a pose reads back bit for bit.
    Rigid3d pose;
    pose.rotation = Eigen::Quaterniond(s.ColumnDouble(first), s.ColumnDouble(first + 1),
                                       s.ColumnDouble(first + 2), s.ColumnDouble(first + 3));
    pose.translation = Eigen::Vector3d(s.ColumnDouble(first + 4), s.ColumnDouble(first + 5),
                                       s.ColumnDouble(first + 6));
    if (!(pose.rotation.norm() > 0)) {
      throw InputError(what + ": " + name + " pose has a zero quaternion");
    }
    return pose;
  };
  row.rough_cam_from_world = read_pose(7, "rough");
  row.cam_from_world = read_pose(14, "final");
  row.num_keypoints = static_cast<int>(s.ColumnInt64(21));
  row.num_matched_points = static_cast<int>(s.ColumnInt64(22));
  row.track_ms = OptionalDouble(s, 23);
  row.extract_ms = OptionalDouble(s, 24);
  row.recover_ms = OptionalDouble(s, 25);
  row.is_keyframe = s.ColumnInt64(26) != 0;
  row.reference_keyframe_id = OptionalId(s, 27, kInvalidFrameId);
  if (!s.IsNull(28)) {
    const std::string reason = s.ColumnText(28);
    const std::optional<FailureReason> parsed = FailureReasonFromString(reason);
    if (!parsed || *parsed == FailureReason::kNone) {
      throw InputError(what + ": unknown lost_reason '" + reason + "'");
    }
    row.lost_reason = *parsed;
  }
  row.run_id = s.ColumnInt64(29);
  return row;
}

std::vector<FrameRow> ReadFrameRows(Statement* s, const std::string& path) {
  std::vector<FrameRow> rows;
  while (s->Step()) rows.push_back(ReadFrameColumns(*s, path));
  return rows;
}

void RefuseExisting(const std::string& path) {
  if (PathExists(path)) {
    throw InputError(path + ": already exists (slamdb creates a new database "
                            "and never overwrites one)");
  }
}

}  // namespace

Database::Database(const std::string& path, Mode mode) : path_(path) {
  const bool in_memory = path == ":memory:";
  THROW_CHECK_MSG(!in_memory || mode == Mode::kCreate,
                  "\":memory:\" databases can only be created");
  if (mode == Mode::kCreate) {
    if (!in_memory) RefuseExisting(path);
  } else if (!PathExists(path)) {
    throw InputError(path + ": no such file");
  }

  // A file: the schema is made under a temporary name and renamed into place,
  // so `path` never holds a database without its schema (not even when the
  // process is killed meanwhile).
  if (mode == Mode::kCreate && !in_memory) CreateSchemaFile(path);
  int flags = mode == Mode::kReadOnly ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE;
  if (mode == Mode::kCreate && in_memory) flags |= SQLITE_OPEN_CREATE;
  db_ = db_internal::OpenDatabase(path, flags);

  try {
    CheckSqlite(sqlite3_busy_timeout(db_, kBusyTimeoutMs), db_, path_, "busy_timeout");
    if (mode == Mode::kCreate && in_memory) {
      ExecuteSql(db_, path_, "BEGIN");
      ExecuteSql(db_, path_, SchemaSql());
      ExecuteSql(db_, path_, "COMMIT");
    } else if (mode == Mode::kCreate) {
      SetWritePragmas();
    } else {
      CheckSchema();
      if (mode == Mode::kReadWrite) SetWritePragmas();
    }
    ExecuteSql(db_, path_, "PRAGMA foreign_keys = ON");
    stmts_ = std::make_unique<Statements>(db_, path_);
    ScopedReset reset(&stmts_->select_last_run);
    THROW_CHECK(stmts_->select_last_run.Step());
    run_id_ = stmts_->select_last_run.ColumnInt64(0);
  } catch (...) {
    stmts_.reset();
    sqlite3_close(db_);
    db_ = nullptr;
    // A database that could not be created completely is not left behind.
    if (mode == Mode::kCreate && !in_memory) RemoveDatabaseFiles(path);
    throw;
  }
}

void Database::SetWritePragmas() {
  // WAL is chosen outside a transaction.
  ExecuteSql(db_, path_, "PRAGMA journal_mode = WAL");
  ExecuteSql(db_, path_, "PRAGMA synchronous = NORMAL");
  // Checkpoint every 10,000 WAL pages (40 MB) instead of SQLite's 1,000: the
  // map pages every batch rewrites are copied into the file once per
  // checkpoint, and there are fewer fsyncs. vamr_desk --sequential:
  // write_bytes 540 -> 417 KB/frame, COMMIT 1.9 -> 1.4 ms/frame.
  const std::string autocheckpoint =
      "PRAGMA wal_autocheckpoint = " + std::to_string(kWalCheckpointPages);
  ExecuteSql(db_, path_, autocheckpoint.c_str());
}

void Database::CreateSchemaFile(const std::string& path) {
  MakeDatabaseFileAtomically(path, "creating", [](const std::string& temp) {
    sqlite3* db = db_internal::OpenDatabase(temp, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    try {
      // The default rollback journal: the schema is in the main file at COMMIT.
      ExecuteSql(db, temp, "BEGIN");
      ExecuteSql(db, temp, SchemaSql());
      ExecuteSql(db, temp, "COMMIT");
    } catch (...) {
      sqlite3_close(db);
      throw;
    }
    sqlite3_close(db);
  });
}

void Database::CreateWith(const std::string& path,
                          const std::function<void(Database&)>& fill) {
  RefuseExisting(path);
  MakeDatabaseFileAtomically(path, "filling", [&](const std::string& temp) {
    Database db(temp, Mode::kCreate);
    fill(db);
    // Closed here: the last connection checkpoints the WAL into the file
    // and removes it.
  });
}

Database::~Database() {
  stmts_.reset();  // Statements are finalized before the connection closes.
  sqlite3_close(db_);
}

void Database::CheckSchema() {
  // The first read of the file: anything that is not SQLite fails here.
  const int rc = sqlite3_exec(db_, "SELECT count(*) FROM sqlite_master", nullptr,
                              nullptr, nullptr);
  if (rc == SQLITE_NOTADB) throw InputError(path_ + ": file is not a database");
  CheckSqlite(rc, db_, path_, "reading the schema");

  std::set<std::string> objects;
  {
    Statement s(db_, path_,
                "SELECT name FROM sqlite_master WHERE type IN ('table', 'view')");
    while (s.Step()) objects.insert(s.ColumnText(0));
  }
  if (!objects.count("frames") || !objects.count("frame_statuses")) {
    throw InputError(path_ + ": not a slamdb database (no frames table)");
  }
  int64_t version = 0;
  {
    Statement s(db_, path_, "PRAGMA user_version");
    if (s.Step()) version = s.ColumnInt64(0);
  }
  if (version != kSchemaVersion) {
    throw InputError(path_ + ": schema version " + std::to_string(version) +
                     ", this slamdb reads version " + std::to_string(kSchemaVersion));
  }
  for (const char* name : kSchemaObjects) {
    if (!objects.count(name)) {
      throw InputError(path_ + ": not a complete slamdb database (no " + name + ")");
    }
  }
}

Database::Transaction::Transaction(Database* db) : db_(db) {
  THROW_CHECK(db_ != nullptr);
  THROW_CHECK_MSG(sqlite3_get_autocommit(db_->db_) != 0,
                  "transactions do not nest");
  // Writers take the write lock up front so a commit never fails on an
  // upgrade; read-only connections open a consistent read snapshot.
  Statement& begin = sqlite3_db_readonly(db_->db_, "main") == 1
                         ? db_->stmts_->begin
                         : db_->stmts_->begin_immediate;
  ScopedReset reset(&begin);
  begin.Run();
}

Database::Transaction::~Transaction() {
  if (!done_) db_internal::RollbackOpenTransaction(db_->db_, &db_->stmts_->rollback);
}

void Database::Transaction::Commit() {
  db_internal::CommitTransaction(&db_->stmts_->commit, &done_);
}

void Database::WriteRun(const RunInfo& run) {
  {
    ScopedReset last(&stmts_->select_last_run);
    THROW_CHECK(stmts_->select_last_run.Step());
    const int64_t last_run = stmts_->select_last_run.ColumnInt64(0);
    THROW_CHECK_MSG(run.run_id >= last_run, "run " + std::to_string(run.run_id) +
                                                " is not after run " +
                                                std::to_string(last_run));
  }
  Statement& s = stmts_->insert_run;
  ScopedReset reset(&s);
  s.BindInt64(1, run.run_id);
  s.BindText(2, run.program_version);
  s.BindText(3, run.started_at.empty() ? UtcNowIso8601() : run.started_at);
  BindOptionalText(&s, 4, run.dataset_path);
  BindOptionalText(&s, 5, run.command_line);
  s.BindText(6, run.config_yaml);
  s.Run();
  run_id_ = run.run_id;
}

void Database::MarkRunFinished(int64_t run_id_arg) {
  const int64_t run_id = run_id_arg == kCurrentRun ? run_id_ : run_id_arg;
  Statement& s = stmts_->finish_run;
  ScopedReset reset(&s);
  s.BindInt64(1, run_id);
  s.BindText(2, UtcNowIso8601());
  s.Run();
}

camera_t Database::WriteCamera(const Camera& camera) {
  const std::string problem = camera.Validate();
  THROW_CHECK_MSG(problem.empty(), problem);
  Statement& s = stmts_->insert_camera;
  ScopedReset reset(&s);
  s.BindText(1, camera.ModelName());
  s.BindInt64(2, camera.width);
  s.BindInt64(3, camera.height);
  const double values[] = {camera.fx, camera.fy, camera.cx, camera.cy, camera.k1,
                           camera.k2, camera.p1, camera.p2, camera.k3, camera.k4};
  for (int i = 0; i < 10; ++i) s.BindDouble(4 + i, values[i]);
  s.Run();
  return sqlite3_last_insert_rowid(db_);
}

void Database::WriteMap(const MapRecord& map, int64_t run_id_arg) {
  const int64_t run_id = run_id_arg == kCurrentRun ? run_id_ : run_id_arg;
  Statement& s = stmts_->insert_map;
  ScopedReset reset(&s);
  s.BindInt64(1, map.map_id);
  s.BindInt64(2, run_id);
  s.BindInt64(3, map.created_frame_id);
  s.BindText(4, ToString(map.reason));
  s.Run();
}

void Database::WriteFrame(const FrameRecord& frame, int64_t run_id_arg) {
  const int64_t run_id = run_id_arg == kCurrentRun ? run_id_ : run_id_arg;
  const size_t num_keypoints = frame.keypoints.size();
  THROW_CHECK_EQ(frame.descriptors.size(), num_keypoints * kDescriptorBytes);
  const bool has_pose = HasPose(frame.status);
  THROW_CHECK_MSG(has_pose || frame.reason != FailureReason::kNone,
                  "frame " << frame.frame_id << " has no pose and no failure reason");
  {
    Statement& s = stmts_->insert_frame;
    ScopedReset reset(&s);
    s.BindInt64(1, frame.frame_id);
    s.BindInt64(2, frame.camera_id);
    s.BindDouble(3, frame.timestamp);
    s.BindText(4, frame.image_path);
    s.BindText(5, ToString(frame.status));
    if (has_pose) {
      s.BindNull(6);
    } else {
      s.BindText(6, ToString(frame.reason));
    }
    BindOptionalId(&s, 7, frame.map_id, kInvalidMapId);
    BindPose(&s, 8, frame.rough_cam_from_world);
    BindPose(&s, 15, frame.cam_from_world);
    s.BindInt64(22, static_cast<int64_t>(num_keypoints));
    s.BindInt64(23, frame.num_matched_points);
    s.BindDouble(24, frame.track_ms);
    s.BindDouble(25, frame.extract_ms);
    s.BindNull(26);  // recover_ms: set when the frame is recovered.
    s.BindInt64(27, frame.is_keyframe ? 1 : 0);
    BindOptionalId(&s, 28, frame.reference_keyframe_id, kInvalidFrameId);
    // lost_reason: the tracker's reason, kept through recovery.
    if (frame.status == FrameStatus::kTracked || frame.reason == FailureReason::kNone) {
      s.BindNull(29);
    } else {
      s.BindText(29, ToString(frame.reason));
    }
    s.BindInt64(30, run_id);
    s.Run();
  }
  {
    Statement& s = stmts_->insert_features;
    ScopedReset reset(&s);
    const std::vector<uint8_t> keypoints = EncodeKeypoints(frame.keypoints);
    s.BindInt64(1, frame.frame_id);
    s.BindInt64(2, static_cast<int64_t>(num_keypoints));
    s.BindBlob(3, keypoints.data(), keypoints.size());
    s.BindBlob(4, frame.descriptors.data(), frame.descriptors.size());
    s.Run();
  }
  for (const FrameMatches& matches : frame.frame_matches) {
    for (const auto& pair : matches.pairs) {
      THROW_CHECK_MSG(pair.first >= 0 && static_cast<size_t>(pair.first) < num_keypoints,
                      "frame " << frame.frame_id << " match to keypoint " << pair.first);
    }
    Statement& s = stmts_->insert_matches;
    ScopedReset reset(&s);
    const std::vector<uint8_t> pairs = EncodeFramePairs(matches.pairs);
    s.BindInt64(1, frame.frame_id);
    s.BindInt64(2, matches.other_frame_id);
    s.BindText(3, matches.kind);
    s.BindInt64(4, static_cast<int64_t>(matches.pairs.size()));
    s.BindBlob(5, pairs.data(), pairs.size());
    s.Run();
  }
  {
    for (const PointMatch& m : frame.point_matches) {
      THROW_CHECK_MSG(m.keypoint_idx >= 0 &&
                          static_cast<size_t>(m.keypoint_idx) < num_keypoints,
                      "frame " << frame.frame_id << " point match of keypoint "
                               << m.keypoint_idx);
    }
    Statement& s = stmts_->insert_point_matches;
    ScopedReset reset(&s);
    const std::vector<uint8_t> pairs = EncodePointMatches(frame.point_matches);
    s.BindInt64(1, frame.frame_id);
    s.BindInt64(2, static_cast<int64_t>(frame.point_matches.size()));
    s.BindBlob(3, pairs.data(), pairs.size());
    s.Run();
  }
}

void Database::UpdateFrameRecovered(frame_t frame_id, map_t map_id,
                                    const Rigid3d& cam_from_world,
                                    double recover_ms, bool is_keyframe) {
  Statement& s = stmts_->update_recovered;
  ScopedReset reset(&s);
  s.BindInt64(1, frame_id);
  BindOptionalId(&s, 2, map_id, kInvalidMapId);
  BindPose(&s, 3, cam_from_world);
  s.BindDouble(10, recover_ms);
  s.BindInt64(11, is_keyframe ? 1 : 0);
  s.Run();
  THROW_CHECK_MSG(sqlite3_changes(db_) == 1,
                  "frame " << frame_id << " is not an untracked frame of " << path_);
}

void Database::UpdateFrameTracked(frame_t frame_id, map_t map_id,
                                  const Rigid3d& cam_from_world,
                                  bool is_keyframe) {
  Statement& s = stmts_->update_tracked;
  ScopedReset reset(&s);
  s.BindInt64(1, frame_id);
  BindOptionalId(&s, 2, map_id, kInvalidMapId);
  BindPose(&s, 3, cam_from_world);
  s.BindInt64(10, is_keyframe ? 1 : 0);
  s.Run();
  THROW_CHECK_MSG(sqlite3_changes(db_) == 1,
                  "frame " << frame_id << " is not a lost frame of " << path_);
}

void Database::WriteRecoveryMatches(frame_t frame_id,
                                    const FrameMatches& neighbor_matches,
                                    const std::vector<PointMatch>& point_matches) {
  THROW_CHECK_EQ(neighbor_matches.kind, "recovery");
  {
    Statement& s = stmts_->replace_matches;
    ScopedReset reset(&s);
    const std::vector<uint8_t> pairs = EncodeFramePairs(neighbor_matches.pairs);
    s.BindInt64(1, frame_id);
    s.BindInt64(2, neighbor_matches.other_frame_id);
    s.BindText(3, neighbor_matches.kind);
    s.BindInt64(4, static_cast<int64_t>(neighbor_matches.pairs.size()));
    s.BindBlob(5, pairs.data(), pairs.size());
    s.Run();
  }
  Statement& s = stmts_->update_point_matches;
  ScopedReset reset(&s);
  const std::vector<uint8_t> pairs = EncodePointMatches(point_matches);
  s.BindInt64(1, frame_id);
  s.BindInt64(2, static_cast<int64_t>(point_matches.size()));
  s.BindBlob(3, pairs.data(), pairs.size());
  s.Run();
  THROW_CHECK_MSG(sqlite3_changes(db_) == 1,
                  "frame " << frame_id << " has no row in " << path_);
  // The row's count follows the matches that replaced the tracker's.
  Statement& count = stmts_->update_matched_points;
  ScopedReset count_reset(&count);
  count.BindInt64(1, frame_id);
  count.BindInt64(2, static_cast<int64_t>(point_matches.size()));
  count.Run();
}

void Database::MarkPointCulled(point3d_t point_id) {
  Statement& s = stmts_->mark_point_culled;
  ScopedReset reset(&s);
  s.BindInt64(1, point_id);
  s.Run();
  THROW_CHECK_MSG(sqlite3_changes(db_) == 1,
                  "point " << point_id << " is not in " << path_);
}

void Database::UpdateFrameUnrecoverable(frame_t frame_id, FailureReason reason,
                                        double recover_ms) {
  THROW_CHECK(reason != FailureReason::kNone);
  Statement& s = stmts_->update_unrecoverable;
  ScopedReset reset(&s);
  s.BindInt64(1, frame_id);
  s.BindText(2, ToString(reason));
  s.BindDouble(3, recover_ms);
  s.Run();
  THROW_CHECK_MSG(sqlite3_changes(db_) == 1,
                  "frame " << frame_id << " is not an untracked frame of " << path_);
}

void Database::UpdateFramePose(frame_t frame_id, const Rigid3d& cam_from_world) {
  Statement& s = stmts_->update_pose;
  ScopedReset reset(&s);
  s.BindInt64(1, frame_id);
  BindPose(&s, 2, cam_from_world);
  s.Run();
  THROW_CHECK_MSG(sqlite3_changes(db_) == 1,
                  "frame " << frame_id << " is not a posed frame of " << path_);
}

void Database::UpdateKeyframeFlag(frame_t frame_id, bool is_keyframe) {
  Statement& s = stmts_->update_keyframe;
  ScopedReset reset(&s);
  s.BindInt64(1, frame_id);
  s.BindInt64(2, is_keyframe ? 1 : 0);
  s.Run();
  THROW_CHECK_MSG(sqlite3_changes(db_) == 1,
                  "frame " << frame_id << " is not in " << path_);
}

namespace {

// Binds the 9 columns of UpsertPointsSql's row `row`.
void BindPoint(Statement* s, int row, const MapPointRecord& point) {
  const int first = row * 9 + 1;
  s->BindInt64(first, point.point_id);
  s->BindInt64(first + 1, point.map_id);
  s->BindDouble(first + 2, point.position.x());
  s->BindDouble(first + 3, point.position.y());
  s->BindDouble(first + 4, point.position.z());
  s->BindText(first + 5, ToString(point.origin));
  s->BindInt64(first + 6, point.created_frame_id);
  s->BindBlob(first + 7, point.descriptor.data(), point.descriptor.size());
  s->BindInt64(first + 8, point.culled ? 1 : 0);
}

void BindObservation(Statement* s, int row, const Observation& o) {
  const int first = row * 3 + 1;
  s->BindInt64(first, o.point_id);
  s->BindInt64(first + 1, o.frame_id);
  s->BindInt64(first + 2, o.keypoint_idx);
}

// Writes `rows` in order: kRowsPerInsert at a time through `many`, the
// rest one at a time through `one`.
template <typename Row, typename BindRow>
void WriteRows(const std::vector<Row>& rows, Statement* many, Statement* one, BindRow bind) {
  size_t i = 0;
  for (; i + kRowsPerInsert <= rows.size(); i += kRowsPerInsert) {
    ScopedReset reset(many);
    for (int r = 0; r < kRowsPerInsert; ++r) bind(many, r, rows[i + r]);
    many->Run();
  }
  for (; i < rows.size(); ++i) {
    ScopedReset reset(one);
    bind(one, 0, rows[i]);
    one->Run();
  }
}

}  // namespace

void Database::WriteMapPoint(const MapPointRecord& point) {
  Statement& s = stmts_->upsert_point;
  ScopedReset reset(&s);
  BindPoint(&s, 0, point);
  s.Run();
}

void Database::WriteMapPoints(const std::vector<MapPointRecord>& points) {
  WriteRows(points, &stmts_->upsert_points, &stmts_->upsert_point, BindPoint);
}

void Database::WriteObservations(const std::vector<Observation>& observations) {
  WriteRows(observations, &stmts_->insert_observations, &stmts_->insert_observation,
            BindObservation);
}

void Database::DeleteObservation(point3d_t point_id, frame_t frame_id) {
  Statement& s = stmts_->delete_observation;
  ScopedReset reset(&s);
  s.BindInt64(1, point_id);
  s.BindInt64(2, frame_id);
  s.Run();
}

void Database::DeleteObservationsOfFrame(frame_t frame_id) {
  Statement& s = stmts_->delete_observations_of_frame;
  ScopedReset reset(&s);
  s.BindInt64(1, frame_id);
  s.Run();
}

void Database::WriteEvent(const EventRecord& event, int64_t run_id_arg) {
  const int64_t run_id = run_id_arg == kCurrentRun ? run_id_ : run_id_arg;
  Statement& s = stmts_->insert_event;
  ScopedReset reset(&s);
  s.BindInt64(1, run_id);
  s.BindText(2, ToString(event.type));
  BindOptionalId(&s, 3, event.frame_id, kInvalidFrameId);
  BindOptionalId(&s, 4, event.map_id, kInvalidMapId);
  BindOptionalText(&s, 5, event.detail);
  s.Run();
}

void Database::WriteMapMerge(const MapMergeRecord& merge, int64_t run_id_arg) {
  const int64_t run_id = run_id_arg == kCurrentRun ? run_id_ : run_id_arg;
  const Sim3d& s = merge.into_from_from;
  THROW_CHECK_MSG(merge.from_map_id != merge.into_map_id,
                  "map " << merge.from_map_id << " merged into itself");
  THROW_CHECK_MSG(s.scale > 0 && std::isfinite(s.scale),
                  "merge of map " << merge.from_map_id << " with scale " << s.scale);
  THROW_CHECK_MSG(s.rotation.norm() > 0,
                  "merge of map " << merge.from_map_id << " with a zero quaternion");
  {
    // The surviving map must still exist: rows moved into a merged map
    // would be lost to every reader of maps_at_end.
    Statement& st = stmts_->select_merged_away;
    ScopedReset reset(&st);
    st.BindInt64(1, merge.into_map_id);
    THROW_CHECK(st.Step());
    THROW_CHECK_MSG(st.ColumnInt64(0) == 0, "map " << merge.into_map_id
                                                   << " was merged away; nothing merges into it");
  }
  {
    // First, so that the schema refuses a bad merge before any row moves.
    Statement& st = stmts_->insert_merge;
    ScopedReset reset(&st);
    st.BindInt64(1, run_id);
    st.BindInt64(2, merge.from_map_id);
    st.BindInt64(3, merge.into_map_id);
    st.BindInt64(4, merge.frame_id);
    st.BindInt64(5, merge.into_keyframe_id);
    st.BindDouble(6, s.scale);
    // The Sim(3) as given (not normalized), so it reads back bit for bit.
    const double values[7] = {s.rotation.w(),    s.rotation.x(),    s.rotation.y(),
                              s.rotation.z(),    s.translation.x(), s.translation.y(),
                              s.translation.z()};
    for (int i = 0; i < 7; ++i) st.BindDouble(7 + i, values[i]);
    st.BindInt64(14, merge.num_inliers);
    st.Run();
  }
  Sim3d into_from_from = s;
  into_from_from.rotation.normalize();
  MoveFramesToMap(merge.from_map_id, merge.into_map_id, into_from_from);
  if (crash_point_ == "merge") ::raise(SIGKILL);
  MovePointsToMap(merge.from_map_id, merge.into_map_id, into_from_from);
}

void Database::MoveFramesToMap(map_t from_map_id, map_t into_map_id,
                               const Sim3d& into_from_from) {
  std::vector<FrameRow> rows;
  {
    Statement& s = stmts_->select_frames_of_map;
    ScopedReset reset(&s);
    s.BindInt64(1, from_map_id);
    // All rows are read before the first update changes the table.
    rows = ReadFrameRows(&s, path_);
  }
  // The same move as the map's in memory (geometry's MovePose); the stored
  // quaternion is normalized first, as Sim3d's algebra needs unit ones.
  const auto moved = [&](const std::optional<Rigid3d>& pose) -> std::optional<Rigid3d> {
    if (!pose) return std::nullopt;
    return MovePose(Rigid3d(pose->rotation, pose->translation), into_from_from);
  };
  Statement& s = stmts_->update_merged_frame;
  for (const FrameRow& row : rows) {
    ScopedReset reset(&s);
    s.BindInt64(1, row.frame_id);
    s.BindInt64(2, into_map_id);
    BindPose(&s, 3, moved(row.rough_cam_from_world));
    BindPose(&s, 10, moved(row.cam_from_world));
    s.Run();
  }
}

void Database::MovePointsToMap(map_t from_map_id, map_t into_map_id,
                               const Sim3d& into_from_from) {
  std::vector<std::pair<point3d_t, Eigen::Vector3d>> points;
  {
    Statement& s = stmts_->select_point_positions_of_map;
    ScopedReset reset(&s);
    s.BindInt64(1, from_map_id);
    while (s.Step()) {
      points.emplace_back(s.ColumnInt64(0), Eigen::Vector3d(s.ColumnDouble(1), s.ColumnDouble(2),
                                                            s.ColumnDouble(3)));
    }
  }
  Statement& s = stmts_->update_merged_point;
  for (const auto& [point_id, position] : points) {
    const Eigen::Vector3d x = into_from_from * position;
    ScopedReset reset(&s);
    s.BindInt64(1, point_id);
    s.BindInt64(2, into_map_id);
    s.BindDouble(3, x.x());
    s.BindDouble(4, x.y());
    s.BindDouble(5, x.z());
    s.Run();
  }
}

std::optional<RunInfo> Database::ReadRun(int64_t run_id) const {
  Statement& s = stmts_->select_run;
  ScopedReset reset(&s);
  s.BindInt64(1, run_id == kCurrentRun ? run_id_ : run_id);
  if (!s.Step()) return std::nullopt;
  RunInfo run;
  run.run_id = s.ColumnInt64(0);
  run.program_version = s.ColumnText(1);
  run.started_at = s.ColumnText(2);
  run.dataset_path = s.ColumnText(3);
  run.command_line = s.ColumnText(4);
  run.config_yaml = s.ColumnText(5);
  run.finished_at = s.ColumnText(6);
  return run;
}

std::vector<std::pair<camera_t, Camera>> Database::ReadCameras() const {
  Statement& s = stmts_->select_cameras;
  ScopedReset reset(&s);
  std::vector<std::pair<camera_t, Camera>> cameras;
  while (s.Step()) {
    Camera c;
    const camera_t id = s.ColumnInt64(0);
    c.width = static_cast<int>(s.ColumnInt64(1));
    c.height = static_cast<int>(s.ColumnInt64(2));
    double* values[] = {&c.fx, &c.fy, &c.cx, &c.cy, &c.k1,
                        &c.k2, &c.p1, &c.p2, &c.k3, &c.k4};
    for (int i = 0; i < 10; ++i) *values[i] = s.ColumnDouble(3 + i);
    if (s.ColumnText(13) == "OPENCV_FISHEYE") c.model = CameraModel::kKannalaBrandt;
    const std::string problem = c.Validate();
    if (!problem.empty()) {
      throw InputError(path_ + ": camera " + std::to_string(id) + ": " + problem);
    }
    cameras.emplace_back(id, c);
  }
  return cameras;
}

std::vector<MapRecord> Database::ReadMaps() const {
  Statement& s = stmts_->select_maps;
  ScopedReset reset(&s);
  std::vector<MapRecord> maps;
  while (s.Step()) {
    MapRecord m;
    m.map_id = s.ColumnInt64(0);
    m.created_frame_id = s.ColumnInt64(1);
    m.reason = ParseMapReason(path_, m.map_id, s.ColumnText(2));
    maps.push_back(m);
  }
  return maps;
}

std::vector<FrameRow> Database::ReadFrames() const {
  Statement& s = stmts_->select_frames;
  ScopedReset reset(&s);
  s.BindInt64(1, run_id_);
  return ReadFrameRows(&s, path_);
}

std::vector<FrameRow> Database::ReadFramesOfAllRuns() const {
  Statement& s = stmts_->select_frames;
  ScopedReset reset(&s);
  s.BindNull(1);
  return ReadFrameRows(&s, path_);
}

frame_t Database::FirstFrameId() const {
  Statement& s = stmts_->select_first_frame;
  ScopedReset reset(&s);
  s.BindInt64(1, run_id_);
  THROW_CHECK(s.Step());
  return s.ColumnInt64(0);
}

std::optional<FrameRow> Database::ReadFrameRow(frame_t frame_id) const {
  Statement& s = stmts_->select_frame;
  ScopedReset reset(&s);
  s.BindInt64(1, frame_id);
  if (!s.Step()) return std::nullopt;
  return ReadFrameColumns(s, path_);
}

std::vector<FrameRow> Database::ReadFramesWithStatus(
    const std::vector<FrameStatus>& statuses) const {
  if (statuses.empty()) return {};
  THROW_CHECK_LE(statuses.size(), 4u);
  Statement& s = stmts_->select_frames_with_status;
  ScopedReset reset(&s);
  // Four placeholders; repeating the last status fills the unused ones.
  for (int i = 0; i < 4; ++i) {
    s.BindText(i + 1, ToString(statuses[std::min<size_t>(i, statuses.size() - 1)]));
  }
  s.BindInt64(5, run_id_);
  return ReadFrameRows(&s, path_);
}

std::optional<FrameRecord> Database::ReadFrameRecord(frame_t frame_id) const {
  const std::optional<FrameRow> row = ReadFrameRow(frame_id);
  if (!row) return std::nullopt;
  const std::string what = path_ + ": frame " + std::to_string(frame_id);
  FrameRecord record;
  record.frame_id = row->frame_id;
  record.camera_id = row->camera_id;
  record.timestamp = row->timestamp;
  record.image_path = row->image_path;
  record.status = row->status;
  record.reason = row->reason;
  record.map_id = row->map_id;
  record.rough_cam_from_world = row->rough_cam_from_world;
  record.cam_from_world = row->cam_from_world;
  record.num_matched_points = row->num_matched_points;
  record.track_ms = row->track_ms.value_or(0);
  record.extract_ms = row->extract_ms.value_or(0);
  record.is_keyframe = row->is_keyframe;
  record.reference_keyframe_id = row->reference_keyframe_id;
  {
    Statement& s = stmts_->select_features;
    ScopedReset reset(&s);
    s.BindInt64(1, frame_id);
    if (s.Step()) {
      const int64_t count = s.ColumnInt64(0);
      size_t size = 0;
      const uint8_t* data = s.ColumnBlob(1, &size);
      record.keypoints = DecodeKeypoints(data, size, what + " keypoints");
      if (static_cast<int64_t>(record.keypoints.size()) != count ||
          count != row->num_keypoints) {
        throw InputError(what + ": keypoint count " + std::to_string(count) +
                         " does not match its blob or the frames row");
      }
      data = s.ColumnBlob(2, &size);
      record.descriptors = DecodeDescriptors(data, size, record.keypoints.size(),
                                             what + " descriptors");
    }
  }
  const size_t num_keypoints = record.keypoints.size();
  {
    Statement& s = stmts_->select_matches;
    ScopedReset reset(&s);
    s.BindInt64(1, frame_id);
    while (s.Step()) {
      FrameMatches m;
      m.other_frame_id = s.ColumnInt64(0);
      m.kind = s.ColumnText(1);
      size_t size = 0;
      const uint8_t* data = s.ColumnBlob(3, &size);
      const std::string blob = what + " matches to frame " + std::to_string(m.other_frame_id);
      m.pairs = DecodeFramePairs(data, size, blob);
      if (static_cast<int64_t>(m.pairs.size()) != s.ColumnInt64(2)) {
        throw InputError(blob + ": pair count does not match the blob");
      }
      for (const auto& pair : m.pairs) {
        if (static_cast<size_t>(pair.first) >= num_keypoints) {
          throw InputError(blob + ": keypoint index " + std::to_string(pair.first) +
                           " out of range");
        }
      }
      record.frame_matches.push_back(std::move(m));
    }
  }
  {
    Statement& s = stmts_->select_point_matches;
    ScopedReset reset(&s);
    s.BindInt64(1, frame_id);
    if (s.Step()) {
      size_t size = 0;
      const uint8_t* data = s.ColumnBlob(1, &size);
      const std::string blob = what + " point matches";
      record.point_matches = DecodePointMatches(data, size, blob);
      if (static_cast<int64_t>(record.point_matches.size()) != s.ColumnInt64(0)) {
        throw InputError(blob + ": pair count does not match the blob");
      }
      for (const PointMatch& m : record.point_matches) {
        if (static_cast<size_t>(m.keypoint_idx) >= num_keypoints) {
          throw InputError(blob + ": keypoint index " +
                           std::to_string(m.keypoint_idx) + " out of range");
        }
      }
    }
  }
  return record;
}

std::vector<MapPointRecord> Database::ReadMapPoints(std::optional<map_t> map_id) const {
  Statement& s = stmts_->select_points;
  ScopedReset reset(&s);
  if (map_id) {
    s.BindInt64(1, *map_id);
  } else {
    s.BindNull(1);
  }
  std::vector<MapPointRecord> points;
  while (s.Step()) {
    MapPointRecord p;
    p.point_id = s.ColumnInt64(0);
    const std::string what = path_ + ": map point " + std::to_string(p.point_id);
    p.map_id = s.ColumnInt64(1);
    p.position = Eigen::Vector3d(s.ColumnDouble(2), s.ColumnDouble(3), s.ColumnDouble(4));
    const std::string origin = s.ColumnText(5);
    const std::optional<PointOrigin> parsed = PointOriginFromString(origin);
    if (!parsed) throw InputError(what + ": unknown origin '" + origin + "'");
    p.origin = *parsed;
    p.created_frame_id = s.ColumnInt64(6);
    if (!s.IsNull(7)) {
      size_t size = 0;
      const uint8_t* data = s.ColumnBlob(7, &size);
      p.descriptor = DecodePointDescriptor(data, size, what + " descriptor");
    }
    p.culled = s.ColumnInt64(8) != 0;
    points.push_back(p);
  }
  return points;
}

namespace {

std::vector<Observation> ReadObservationRows(Statement* s) {
  std::vector<Observation> observations;
  while (s->Step()) {
    Observation o;
    o.point_id = s->ColumnInt64(0);
    o.frame_id = s->ColumnInt64(1);
    o.keypoint_idx = static_cast<int32_t>(s->ColumnInt64(2));
    observations.push_back(o);
  }
  return observations;
}

}  // namespace

std::vector<Observation> Database::ReadObservations() const {
  Statement& s = stmts_->select_observations;
  ScopedReset reset(&s);
  return ReadObservationRows(&s);
}

std::vector<Observation> Database::ReadObservationsOfFrame(frame_t frame_id) const {
  Statement& s = stmts_->select_observations_of_frame;
  ScopedReset reset(&s);
  s.BindInt64(1, frame_id);
  return ReadObservationRows(&s);
}

std::vector<EventRecord> Database::ReadEvents() const {
  Statement& s = stmts_->select_events;
  ScopedReset reset(&s);
  s.BindInt64(1, run_id_);
  std::vector<EventRecord> events;
  while (s.Step()) {
    EventRecord e;
    const std::string type = s.ColumnText(0);
    const std::optional<EventType> parsed = EventTypeFromString(type);
    if (!parsed) throw InputError(path_ + ": unknown event type '" + type + "'");
    e.type = *parsed;
    e.frame_id = OptionalId(s, 1, kInvalidFrameId);
    e.map_id = OptionalId(s, 2, kInvalidMapId);
    e.detail = s.ColumnText(3);
    events.push_back(e);
  }
  return events;
}

std::vector<MapMergeRecord> Database::ReadMapMerges(int64_t run_id) const {
  Statement& s = stmts_->select_merges;
  ScopedReset reset(&s);
  s.BindInt64(1, run_id == kCurrentRun ? run_id_ : run_id);
  std::vector<MapMergeRecord> merges;
  while (s.Step()) {
    MapMergeRecord m;
    m.from_map_id = s.ColumnInt64(0);
    m.into_map_id = s.ColumnInt64(1);
    m.frame_id = s.ColumnInt64(2);
    m.into_keyframe_id = s.ColumnInt64(3);
    Sim3d& sim = m.into_from_from;
    sim.scale = s.ColumnDouble(4);
    // Assigned, not normalized, so the transform reads back bit for bit.
    sim.rotation = Eigen::Quaterniond(s.ColumnDouble(5), s.ColumnDouble(6), s.ColumnDouble(7),
                                      s.ColumnDouble(8));
    sim.translation = Eigen::Vector3d(s.ColumnDouble(9), s.ColumnDouble(10), s.ColumnDouble(11));
    m.num_inliers = static_cast<int>(s.ColumnInt64(12));
    if (!(sim.rotation.norm() > 0)) {
      throw InputError(path_ + ": merge of map " + std::to_string(m.from_map_id) +
                       " has a zero quaternion");
    }
    merges.push_back(m);
  }
  return merges;
}

std::vector<MapAtEnd> Database::ReadMapsAtEnd() const {
  Statement& s = stmts_->select_maps_at_end;
  ScopedReset reset(&s);
  std::vector<MapAtEnd> maps;
  while (s.Step()) {
    MapAtEnd m;
    m.map_id = s.ColumnInt64(0);
    m.created_frame_id = s.ColumnInt64(1);
    m.reason = ParseMapReason(path_, m.map_id, s.ColumnText(2));
    m.frames = s.ColumnInt64(3);
    m.posed_frames = s.ColumnInt64(4);
    m.keyframes = s.ColumnInt64(5);
    maps.push_back(m);
  }
  return maps;
}

Completeness Database::ReadCompleteness() const {
  Statement& s = stmts_->select_completeness;
  ScopedReset reset(&s);
  Completeness c;
  if (!s.Step()) return c;
  // sum() over no rows is NULL; ColumnInt64 reads NULL as 0.
  c.frames = s.ColumnInt64(0);
  c.tracked = s.ColumnInt64(1);
  c.recovered = s.ColumnInt64(2);
  c.untracked = s.ColumnInt64(3);
  c.online_tcr = OptionalDouble(s, 4);
  c.overall_tcr = OptionalDouble(s, 5);
  return c;
}

void Database::CopyTo(const std::string& dest_path) const {
  if (PathExists(dest_path)) {
    throw InputError(dest_path + ": already exists (not overwritten)");
  }
  Statement s(db_, path_, "VACUUM INTO ?1");
  s.BindText(1, dest_path);
  s.Run();
}

void Database::FinishWriting() {
  // Checkpoints the WAL into the file and removes the -wal and -shm files;
  // needs every other connection closed.
  ExecuteSql(db_, path_, "PRAGMA journal_mode = DELETE");
}

void Database::SetWalCommitHook(std::function<void(int)> on_commit) {
  if (path_ == ":memory:") return;
  wal_commit_hook_ = std::move(on_commit);
  if (wal_commit_hook_) {
    // Replaces the auto-checkpoint, which is a WAL hook too.
    sqlite3_wal_hook(
        db_,
        [](void* hook, sqlite3*, const char*, int pages) {
          (*static_cast<std::function<void(int)>*>(hook))(pages);
          return SQLITE_OK;
        },
        &wal_commit_hook_);
  } else {
    CheckSqlite(sqlite3_wal_autocheckpoint(db_, kWalCheckpointPages), db_, path_,
                "wal_autocheckpoint");
  }
}

bool Database::CheckpointPassive() {
  int wal_pages = 0;
  int copied = 0;
  const int rc = sqlite3_wal_checkpoint_v2(db_, "main", SQLITE_CHECKPOINT_PASSIVE,
                                           &wal_pages, &copied);
  // SQLITE_BUSY: another checkpoint is running; this one is not needed.
  if (rc == SQLITE_BUSY) return true;
  CheckSqlite(rc, db_, path_, "wal_checkpoint(PASSIVE)");
  return wal_pages >= 0;
}

std::vector<StatementProfile> Database::StatementProfiles() const {
  std::vector<StatementProfile> profiles;
  for (const Statement* s : stmts_->All()) {
    const db_internal::StatementStats& stats = s->stats();
    if (stats.executions == 0) continue;
    profiles.push_back(
        {s->sql(), stats.executions, stats.rows_changed, stats.bytes_bound, stats.step_ms});
  }
  std::stable_sort(profiles.begin(), profiles.end(),
                   [](const StatementProfile& a, const StatementProfile& b) {
                     return a.step_ms > b.step_ms;
                   });
  return profiles;
}

int64_t Database::PagesWritten() const {
  int current = 0, highwater = 0;
  CheckSqlite(sqlite3_db_status(db_, SQLITE_DBSTATUS_CACHE_WRITE, &current, &highwater, 0),
              db_, path_, "sqlite3_db_status");
  return current;
}

int64_t Database::PageSize() const {
  Statement s(db_, path_, "PRAGMA page_size");
  THROW_CHECK(s.Step());
  return s.ColumnInt64(0);
}

std::string Database::IntegrityCheck() const {
  Statement& s = stmts_->integrity_check;
  ScopedReset reset(&s);
  std::string report;
  while (s.Step()) {
    if (!report.empty()) report += '\n';
    report += s.ColumnText(0);
  }
  return report;
}

}  // namespace slamdb

#undef SLAMDB_FRAME_COLUMNS
