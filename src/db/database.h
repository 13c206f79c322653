// The slamdb database: one SQLite file per run, schema in schema/slamdb.sql.
// A database made by `slamdb_run --map BASE.db` starts as a copy of BASE.db
// and adds the new run after its runs; a connection reads and writes the
// last run (run_id()) and sees the earlier runs' frames only through the
// *AllRuns readers and the frame-id lookups (the loaded map's keyframes).
// The only code in slamdb that includes sqlite3.h lives in this folder.
//
// Contract:
// - Opening checks PRAGMA user_version against kSchemaVersion and refuses any
//   other version (and any file that is not a slamdb database) with an
//   InputError naming the file: there is no silent migration.
// - Connections use WAL with synchronous=NORMAL and foreign keys on; a
//   writing connection checkpoints every 10,000 WAL pages (the -wal file
//   grows to about 40 MB while it writes; FinishWriting folds it in), or
//   leaves that to another connection (SetWalCommitHook).
// - Every SQLite error becomes an InputError (user-caused: bad/locked file) or
//   a CheckError (API misuse), whose message names the file and the statement.
// - All values go through bound parameters; statements are prepared once per
//   connection and reused.
// - Poses are stored as quaternion (w, x, y, z) + translation columns, NULL
//   when absent, and read back bit for bit. Blobs use the layouts documented in
//   the schema (db/blob.h); a malformed blob read back is an InputError.
//
// Thread safety: a Database is used by one thread at a time. Readers on other
// threads open their own read-only connection to the same file (WAL lets them
// read while the writer writes).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "geometry/camera.h"
#include "geometry/rigid3.h"
#include "scene/frame_record.h"
#include "scene/map_point.h"
#include "scene/types.h"

struct sqlite3;

namespace slamdb {

struct RunInfo {
  int64_t run_id = 1;
  std::string program_version;
  std::string started_at;  // ISO 8601 UTC; filled by WriteRun when empty.
  std::string dataset_path;
  std::string command_line;
  std::string config_yaml;
  std::string finished_at;  // Empty while running or after a crash.
};

// A frames row without its feature payloads.
struct FrameRow {
  frame_t frame_id = kInvalidFrameId;
  int64_t run_id = 1;
  camera_t camera_id = 1;
  double timestamp = 0;
  std::string image_path;
  FrameStatus status = FrameStatus::kLost;
  FailureReason reason = FailureReason::kNone;  // kNone when it has a pose.
  // Why the tracker lost the frame, kept when it is recovered or found
  // unrecoverable (kNone for frames the tracker tracked).
  FailureReason lost_reason = FailureReason::kNone;
  map_t map_id = kInvalidMapId;
  std::optional<Rigid3d> rough_cam_from_world;
  std::optional<Rigid3d> cam_from_world;
  int num_keypoints = 0;
  int num_matched_points = 0;
  std::optional<double> track_ms;
  std::optional<double> extract_ms;
  std::optional<double> recover_ms;
  bool is_keyframe = false;
  frame_t reference_keyframe_id = kInvalidFrameId;
};

// A row of the maps_at_end view: a map the run ends with (one it made or
// loaded and did not merge into another), with the run's frames in it.
struct MapAtEnd {
  map_t map_id = kInvalidMapId;
  frame_t created_frame_id = kInvalidFrameId;
  MapReason reason = MapReason::kInit;
  int64_t frames = 0;
  int64_t posed_frames = 0;
  int64_t keyframes = 0;
};

struct Completeness {
  int64_t frames = 0;
  int64_t tracked = 0;
  int64_t recovered = 0;
  int64_t untracked = 0;
  std::optional<double> online_tcr;   // tracked / frames
  std::optional<double> overall_tcr;  // (tracked + recovered) / frames
};

// What one prepared statement of a connection did since it was opened
// (Database::StatementProfiles): executions, rows inserted, updated or
// deleted, bytes of the bound parameters (8 per number, texts and blobs by
// size) and the time spent stepping it.
struct StatementProfile {
  std::string sql;
  int64_t executions = 0;
  int64_t rows_changed = 0;
  int64_t bytes_bound = 0;
  double step_ms = 0;
};

class Database {
 public:
  static constexpr int kSchemaVersion = 7;
  // The run_id default of the writers: the connection's run_id().
  static constexpr int64_t kCurrentRun = -1;

  enum class Mode {
    kReadOnly,   // Existing database, read only.
    kReadWrite,  // Existing database.
    kCreate,     // New database: the file must not exist; schema is created.
  };

  // Throws InputError: missing file (kReadOnly/kReadWrite), existing file
  // (kCreate), not a slamdb database, other schema version, unwritable.
  // ":memory:" with kCreate gives an in-memory database (tests).
  Database(const std::string& path, Mode mode);

  // Creates the database `path` (which must not exist) with what `fill`
  // writes into it, at once: the file is made and filled under a temporary
  // name and renamed into place, so a process killed meanwhile leaves no
  // file at `path`, and a run's database is never seen without its runs
  // row. Throws as the constructor (kCreate) and as `fill`.
  static void CreateWith(const std::string& path,
                         const std::function<void(Database&)>& fill);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  const std::string& path() const { return path_; }
  // The run this connection reads and writes: the last one of the runs
  // table when opened (1 when it has none), then the one WriteRun wrote.
  int64_t run_id() const { return run_id_; }

  // RAII transaction: BEGIN on construction, ROLLBACK in the destructor unless
  // Commit() was called. Not nestable.
  class Transaction {
   public:
    explicit Transaction(Database* db);
    ~Transaction();
    void Commit();

   private:
    Database* db_;
    bool done_ = false;
  };

  // Writing. Each call is one statement group; wrap calls in a Transaction to
  // make them atomic (the DatabaseWriter does). Rows that violate the schema
  // (e.g. a tracked frame without a pose, a duplicate id, a missing parent
  // row) throw CheckError naming the file: they are bugs in the caller.
  // run.run_id must be above every run in the file; it becomes run_id().
  void WriteRun(const RunInfo& run);
  // Sets runs.finished_at to now (UTC): the run is complete.
  void MarkRunFinished(int64_t run_id = kCurrentRun);
  camera_t WriteCamera(const Camera& camera);  // Returns the new camera_id.
  void WriteMap(const MapRecord& map, int64_t run_id = kCurrentRun);
  // The frames row, frame_features, frame_matches and frame_point_matches
  // (the latter two rows are written even when empty). The reason column is
  // NULL for tracked and recovered frames, whatever frame.reason holds; an
  // untracked frame needs a reason other than kNone.
  void WriteFrame(const FrameRecord& frame, int64_t run_id = kCurrentRun);
  // Marks a frame recovered (status, pose, recover_ms, keyframe flag, map).
  // The Update* calls check their precondition (the frame exists and is
  // untracked, resp. posed) and throw CheckError otherwise.
  void UpdateFrameRecovered(frame_t frame_id, map_t map_id,
                            const Rigid3d& cam_from_world, double recover_ms,
                            bool is_keyframe);
  // Gives a frame written as untracked its online pose after all (the
  // initializer's reference frame becomes tracked when the map is made).
  void UpdateFrameTracked(frame_t frame_id, map_t map_id,
                          const Rigid3d& cam_from_world, bool is_keyframe);
  // Marks an untracked frame unrecoverable with a reason and recover_ms.
  void UpdateFrameUnrecoverable(frame_t frame_id, FailureReason reason,
                                double recover_ms);
  // The recovery worker's matches of a frame it registered: the 2D-2D
  // matches to the neighbour it was registered against (kind "recovery",
  // replacing an earlier attempt's) and its inlier 2D-3D matches, which
  // replace the tracker's in frame_point_matches (and its row's
  // num_matched_points).
  void WriteRecoveryMatches(frame_t frame_id, const FrameMatches& neighbor_matches,
                            const std::vector<PointMatch>& point_matches);
  // Final pose update of an already posed frame (after bundle adjustment).
  void UpdateFramePose(frame_t frame_id, const Rigid3d& cam_from_world);
  void UpdateKeyframeFlag(frame_t frame_id, bool is_keyframe);
  // Insert or replace (positions change after bundle adjustment).
  void WriteMapPoint(const MapPointRecord& point);
  // WriteMapPoint of each, in order, 32 rows per statement (as
  // WriteObservations).
  void WriteMapPoints(const std::vector<MapPointRecord>& points);
  // Marks a point removed from the map (its row and observations stay).
  void MarkPointCulled(point3d_t point_id);
  void WriteObservations(const std::vector<Observation>& observations);
  void DeleteObservation(point3d_t point_id, frame_t frame_id);
  // Every observation by `frame_id` (a culled keyframe's), in one statement.
  void DeleteObservationsOfFrame(frame_t frame_id);
  void WriteEvent(const EventRecord& event, int64_t run_id = kCurrentRun);
  // Records a merge (a map_merges row) and moves every frames and map_points
  // row of from_map_id (lost frames and culled points too) into into_map_id:
  // rough and final poses, where not NULL, become MovePose(pose,
  // into_from_from) (R' = R Rs^-1, t' = s t - R' ts), positions
  // into_from_from * x. Observations, events and from_map_id's maps row
  // stay. Several statements: run it in a Transaction (a DatabaseWriter job
  // is one). Rows written for from_map_id later are not moved. The 'merge'
  // event is the caller's (WriteEvent). CheckError: from == into, either
  // map merged away before, scale <= 0, a missing maps row.
  void WriteMapMerge(const MapMergeRecord& merge, int64_t run_id = kCurrentRun);

  // Reading.
  std::optional<RunInfo> ReadRun(int64_t run_id = kCurrentRun) const;
  std::vector<std::pair<camera_t, Camera>> ReadCameras() const;
  std::vector<MapRecord> ReadMaps() const;
  // The run's frames, ordered by frame_id (their ids follow the earlier
  // runs'); ReadFramesOfAllRuns adds the earlier runs' frames.
  std::vector<FrameRow> ReadFrames() const;
  std::vector<FrameRow> ReadFramesOfAllRuns() const;
  // The id of the run's first frame: the lowest of its frames, or one past
  // every frame in the file when it has none yet (0 in an empty file).
  frame_t FirstFrameId() const;
  std::optional<FrameRow> ReadFrameRow(frame_t frame_id) const;
  // The run's frames with a status in `statuses`, ordered by frame_id.
  std::vector<FrameRow> ReadFramesWithStatus(
      const std::vector<FrameStatus>& statuses) const;
  // The whole record including keypoints, descriptors and matches (frame
  // matches ordered by (other_frame_id, kind)); reason is kNone for posed
  // frames and track_ms/extract_ms are 0 when NULL. It runs several queries:
  // a reader that needs one snapshot while a writer writes wraps the calls in
  // a Transaction (BEGIN on a read-only connection).
  std::optional<FrameRecord> ReadFrameRecord(frame_t frame_id) const;
  std::vector<MapPointRecord> ReadMapPoints(
      std::optional<map_t> map_id = std::nullopt) const;
  std::vector<Observation> ReadObservations() const;
  std::vector<Observation> ReadObservationsOfFrame(frame_t frame_id) const;
  std::vector<EventRecord> ReadEvents() const;  // The run's, in order.
  // The run's merges in the order they were written; the Sim(3) reads back
  // bit for bit (not normalized).
  std::vector<MapMergeRecord> ReadMapMerges(int64_t run_id = kCurrentRun) const;
  // The maps_at_end view (of the last run in the file), by map_id.
  std::vector<MapAtEnd> ReadMapsAtEnd() const;
  Completeness ReadCompleteness() const;        // Of the run's frames.

  // Runs PRAGMA integrity_check; returns "ok" or SQLite's report.
  std::string IntegrityCheck() const;

  // Writes a consistent copy of the whole database (committed state) to
  // `dest_path`, which must not exist.
  void CopyTo(const std::string& dest_path) const;

  // Ends a writing session: the database leaves WAL mode (rollback journal
  // again), so the file is complete by itself and a later read-only opening
  // leaves no -wal / -shm files behind. No other connection may be open.
  void FinishWriting();

  // WAL checkpoints by another connection (the DatabaseWriter's checkpoint
  // thread). SetWalCommitHook: this connection stops checkpointing at its
  // commits and calls `on_commit(pages)` after each, with the pages the WAL
  // then holds; an empty function gives the commits their checkpoints back
  // (every kWalCheckpointPages). The hook runs on the committing thread,
  // inside Commit, and must not use the connection. No-op for ":memory:".
  // CheckpointPassive: copies the committed WAL pages into the file without
  // waiting for (or blocking) a writer on another connection; false when
  // the database is not in WAL mode.
  static constexpr int kWalCheckpointPages = 10000;
  void SetWalCommitHook(std::function<void(int)> on_commit);
  bool CheckpointPassive();

  // Benchmarks: the statements of this connection that ran, most time
  // first; and the pages it wrote (to the WAL, or to the file without one;
  // SQLITE_DBSTATUS_CACHE_WRITE) and their size in bytes.
  std::vector<StatementProfile> StatementProfiles() const;
  int64_t PagesWritten() const;
  int64_t PageSize() const;

  // The raw connection, for the db layer's own helpers only.
  sqlite3* handle() const { return db_; }

  // Test hook (crash-safety tests): with "merge", WriteMapMerge kills the
  // process with SIGKILL halfway, after moving the frames and before the
  // points, inside the writer's transaction. "" (the default): none.
  // slamdb_run sets it from the environment variable SLAMDB_TEST_CRASH_AT.
  void SetCrashPointForTesting(std::string name) { crash_point_ = std::move(name); }

 private:
  // Refuses files that are not slamdb databases of kSchemaVersion.
  void CheckSchema();
  // The journal and temporary-storage settings of a writing connection.
  void SetWritePragmas();
  // WriteMapMerge's moves; into_from_from has a unit quaternion.
  void MoveFramesToMap(map_t from_map_id, map_t into_map_id, const Sim3d& into_from_from);
  void MovePointsToMap(map_t from_map_id, map_t into_map_id, const Sim3d& into_from_from);
  // Makes `path` a database holding the schema (see the constructor).
  static void CreateSchemaFile(const std::string& path);

  std::string path_;
  int64_t run_id_ = 1;
  sqlite3* db_ = nullptr;
  struct Statements;
  std::unique_ptr<Statements> stmts_;  // Prepared statements, reused.
  std::function<void(int)> wal_commit_hook_;  // SetWalCommitHook.
  std::string crash_point_;                   // SetCrashPointForTesting.
};

// The schema SQL compiled into the binary from schema/slamdb.sql.
const char* SchemaSql();

}  // namespace slamdb
