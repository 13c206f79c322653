// Internal to src/db: the error funnel every sqlite3 call goes through and a
// prepared statement that is compiled once and reused. Nothing outside the db
// layer includes this header (it pulls in sqlite3.h).
//
// Thread safety: a Statement belongs to one connection and is used by one
// thread at a time, like its Database.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include <sqlite3.h>

namespace slamdb {
namespace db_internal {

// The error funnel: does nothing for SQLITE_OK, SQLITE_ROW and SQLITE_DONE,
// otherwise throws with the message "PATH: SQLITE_ERRMSG" (plus " [CONTEXT]"
// when given). Constraint violations, misuse, bad bindings and SQL errors
// are bugs in slamdb and throw CheckError; everything else (I/O errors, a
// locked, read-only, corrupt or foreign file) throws InputError.
void CheckSqlite(int rc, sqlite3* db, const std::string& path,
                 const std::string& context);

// Runs SQL text that returns no rows (possibly several statements).
void ExecuteSql(sqlite3* db, const std::string& path, const char* sql);

// What a statement did since it was prepared (benchmarks, `slamdb_run
// --db-profile`): executions (resets after at least one step), rows it
// inserted, updated or deleted, the bytes of the parameters bound (8 per
// number, the size of texts and blobs) and the time spent in sqlite3_step.
struct StatementStats {
  int64_t executions = 0;
  int64_t rows_changed = 0;
  int64_t bytes_bound = 0;
  double step_ms = 0;
};

class Statement {
 public:
  // Prepares `sql` (one statement, single line so errors stay one line).
  Statement(sqlite3* db, const std::string& path, const char* sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  // Parameters are 1-based, as in sqlite3_bind_*.
  void BindInt64(int i, int64_t value);
  void BindDouble(int i, double value);
  void BindText(int i, const std::string& value);
  // Binds an empty blob (not NULL) when size is 0.
  void BindBlob(int i, const void* data, size_t size);
  void BindNull(int i);

  // Steps once: true when a row is ready, false when done; throws on error.
  bool Step();
  // Steps a statement that returns no rows to completion.
  void Run();
  // Rewinds and clears the bindings, releasing any read snapshot.
  void Reset();

  // Columns are 0-based, as in sqlite3_column_*.
  bool IsNull(int col) const;
  int64_t ColumnInt64(int col) const;
  double ColumnDouble(int col) const;
  std::string ColumnText(int col) const;
  // Null data with size 0 for an empty blob.
  const uint8_t* ColumnBlob(int col, size_t* size) const;

  sqlite3* db() const { return db_; }
  const char* sql() const { return sqlite3_sql(stmt_); }
  const StatementStats& stats() const { return stats_; }

 private:
  sqlite3* db_;
  const std::string& path_;
  sqlite3_stmt* stmt_ = nullptr;
  StatementStats stats_;
  bool stepped_ = false;  // Since the last Reset().
};

// Resets a statement when leaving the scope, also on exceptions, so a SELECT
// never keeps its read snapshot (which would block WAL checkpoints).
class ScopedReset {
 public:
  explicit ScopedReset(Statement* statement) : statement_(statement) {}
  ~ScopedReset() { statement_->Reset(); }
  ScopedReset(const ScopedReset&) = delete;
  ScopedReset& operator=(const ScopedReset&) = delete;

 private:
  Statement* statement_;
};

// sqlite3_open_v2 of `path` with `flags`; a file that cannot be opened is an
// InputError "<path>: cannot open database: <sqlite's message>" (nothing is
// left open then).
sqlite3* OpenDatabase(const std::string& path, int flags);

// The ends of the RAII transactions of Database and ColmapDatabase: COMMIT
// once (CheckError the second time), and, from a destructor, ROLLBACK when
// `db` is still in a transaction (errors swallowed; SQLite rolls back on
// close anyway).
void CommitTransaction(Statement* commit, bool* done);
void RollbackOpenTransaction(sqlite3* db, Statement* rollback) noexcept;

}  // namespace db_internal
}  // namespace slamdb
