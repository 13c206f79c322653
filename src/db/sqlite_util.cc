#include "db/sqlite_util.h"

#include <chrono>

#include "util/check.h"

namespace slamdb {
namespace db_internal {

void CheckSqlite(int rc, sqlite3* db, const std::string& path,
                 const std::string& context) {
  if (rc == SQLITE_OK || rc == SQLITE_ROW || rc == SQLITE_DONE) return;
  std::string message = path + ": ";
  // The connection's message matches rc only when the call set it.
  message += (db != nullptr && sqlite3_errcode(db) == rc) ? sqlite3_errmsg(db)
                                                          : sqlite3_errstr(rc);
  if (!context.empty()) message += " [" + context + "]";
  switch (rc & 0xff) {
    case SQLITE_CONSTRAINT:
    case SQLITE_MISUSE:
    case SQLITE_RANGE:
    case SQLITE_ERROR:
    case SQLITE_MISMATCH:
      throw CheckError(message);
    default:
      throw InputError(message);
  }
}

void ExecuteSql(sqlite3* db, const std::string& path, const char* sql) {
  char* error = nullptr;
  const int rc = sqlite3_exec(db, sql, nullptr, nullptr, &error);
  if (error != nullptr) sqlite3_free(error);  // The same text as errmsg.
  CheckSqlite(rc, db, path, "");
}

Statement::Statement(sqlite3* db, const std::string& path, const char* sql)
    : db_(db), path_(path) {
  CheckSqlite(sqlite3_prepare_v3(db_, sql, -1, SQLITE_PREPARE_PERSISTENT,
                                 &stmt_, nullptr),
              db_, path_, sql);
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

void Statement::BindInt64(int i, int64_t value) {
  stats_.bytes_bound += 8;
  CheckSqlite(sqlite3_bind_int64(stmt_, i, value), db_, path_, sqlite3_sql(stmt_));
}

void Statement::BindDouble(int i, double value) {
  stats_.bytes_bound += 8;
  CheckSqlite(sqlite3_bind_double(stmt_, i, value), db_, path_, sqlite3_sql(stmt_));
}

void Statement::BindText(int i, const std::string& value) {
  stats_.bytes_bound += static_cast<int64_t>(value.size());
  CheckSqlite(sqlite3_bind_text(stmt_, i, value.data(),
                                static_cast<int>(value.size()), SQLITE_TRANSIENT),
              db_, path_, sqlite3_sql(stmt_));
}

void Statement::BindBlob(int i, const void* data, size_t size) {
  stats_.bytes_bound += static_cast<int64_t>(size);
  // sqlite3_bind_blob binds NULL for a null pointer; an empty payload must
  // stay an (empty) blob for the NOT NULL columns.
  const int rc = size == 0 ? sqlite3_bind_zeroblob(stmt_, i, 0)
                           : sqlite3_bind_blob64(stmt_, i, data, size,
                                                 SQLITE_TRANSIENT);
  CheckSqlite(rc, db_, path_, sqlite3_sql(stmt_));
}

void Statement::BindNull(int i) {
  CheckSqlite(sqlite3_bind_null(stmt_, i), db_, path_, sqlite3_sql(stmt_));
}

bool Statement::Step() {
  using Clock = std::chrono::steady_clock;
  const int64_t changes_before = sqlite3_total_changes64(db_);
  const Clock::time_point start = Clock::now();
  const int rc = sqlite3_step(stmt_);
  stats_.step_ms += std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  stats_.rows_changed += sqlite3_total_changes64(db_) - changes_before;
  stepped_ = true;
  CheckSqlite(rc, db_, path_, sqlite3_sql(stmt_));
  return rc == SQLITE_ROW;
}

void Statement::Run() {
  while (Step()) {
  }
}

void Statement::Reset() {
  // sqlite3_reset repeats the last step's error, which Step already reported.
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
  if (stepped_) ++stats_.executions;
  stepped_ = false;
}

bool Statement::IsNull(int col) const {
  return sqlite3_column_type(stmt_, col) == SQLITE_NULL;
}

int64_t Statement::ColumnInt64(int col) const {
  return sqlite3_column_int64(stmt_, col);
}

double Statement::ColumnDouble(int col) const {
  return sqlite3_column_double(stmt_, col);
}

std::string Statement::ColumnText(int col) const {
  const unsigned char* text = sqlite3_column_text(stmt_, col);
  const int bytes = sqlite3_column_bytes(stmt_, col);
  return text == nullptr ? std::string()
                         : std::string(reinterpret_cast<const char*>(text), bytes);
}

const uint8_t* Statement::ColumnBlob(int col, size_t* size) const {
  const void* data = sqlite3_column_blob(stmt_, col);
  *size = static_cast<size_t>(sqlite3_column_bytes(stmt_, col));
  return static_cast<const uint8_t*>(data);
}

sqlite3* OpenDatabase(const std::string& path, int flags) {
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &db, flags, nullptr);
  if (rc != SQLITE_OK) {
    const std::string message = db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
    sqlite3_close(db);
    throw InputError(path + ": cannot open database: " + message);
  }
  return db;
}

void CommitTransaction(Statement* commit, bool* done) {
  THROW_CHECK_MSG(!*done, "transaction already committed");
  ScopedReset reset(commit);
  commit->Run();
  *done = true;
}

void RollbackOpenTransaction(sqlite3* db, Statement* rollback) noexcept {
  if (sqlite3_get_autocommit(db) != 0) return;
  try {
    ScopedReset reset(rollback);
    rollback->Run();
  } catch (...) {
    // Nothing to report from a destructor.
  }
}

}  // namespace db_internal
}  // namespace slamdb
