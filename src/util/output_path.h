// All-or-nothing output: a tool writes into a temporary sibling of the final
// path and Commit()s it into place with rename(2) at the end. If the tool fails
// first, the destructor deletes the temporary, so no half-written file or
// folder is left behind.
//
// kInPlaceDatabase is the exception, for slamdb_run's database: it is written
// at its final path from the start, so readers (sqlite3, slamdb_report) can
// follow a running SLAM and a crash leaves the committed frames for
// `slamdb_run --resume`. An old file there is deleted when the output is
// made (with overwrite), and the new one, with its SQLite side files, when
// the tool fails before Commit(); a killed process deletes nothing.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

namespace slamdb {

class ScopedOutput {
 public:
  enum class Kind { kFile, kDirectory, kInPlaceDatabase };

  // Throws InputError when the parent folder does not exist or is not
  // writable, or when `final_path` exists and `overwrite` is false.
  ScopedOutput(const std::string& final_path, Kind kind, bool overwrite);
  ~ScopedOutput();
  ScopedOutput(const ScopedOutput&) = delete;
  ScopedOutput& operator=(const ScopedOutput&) = delete;

  // Where to write now (a file path, or a created, empty folder).
  const std::string& temp_path() const { return temp_path_; }
  const std::string& final_path() const { return final_path_; }

  // Moves the temporary into place (replacing an old output when allowed).
  void Commit();

 private:
  std::string final_path_;
  std::string temp_path_;
  Kind kind_;
  bool overwrite_;
  bool committed_ = false;
};

// Deletes an SQLite database file and its side files (-wal, -shm,
// -journal); missing ones are no error.
void RemoveDatabaseFiles(const std::string& path);
// Makes the SQLite database file `path` by make(temp) under a temporary
// sibling name (path + "." + what + "-PID"), renamed into place once made,
// so `path` never holds half a database. The temporary files are removed
// when make throws (rethrown) or the rename fails (InputError naming path).
void MakeDatabaseFileAtomically(const std::string& path, const std::string& what,
                                const std::function<void(const std::string& temp)>& make);
// Bytes of an SQLite database on disk: the file plus its -wal when there is
// one (the -shm index is not data); nullopt when the file is missing.
std::optional<int64_t> DatabaseFileBytes(const std::string& path);
bool PathExists(const std::string& path);
bool IsDirectory(const std::string& path);
bool IsRegularFile(const std::string& path);
// Writes `text` to `path` all at once: into a temporary sibling, renamed into
// place (replacing an existing file). Throws InputError naming the file.
void WriteFileAtomically(const std::string& path, const std::string& text);
// Reads a whole file; throws InputError naming the file if unreadable.
std::string ReadFileToString(const std::string& path);
// `path` joined to `base` unless it is absolute.
std::string JoinPath(const std::string& base, const std::string& path);

}  // namespace slamdb
