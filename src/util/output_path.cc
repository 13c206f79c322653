#include "util/output_path.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "util/check.h"

namespace fs = std::filesystem;

namespace slamdb {

void RemoveDatabaseFiles(const std::string& path) {
  std::error_code ec;
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) {
    fs::remove(path + suffix, ec);
  }
}

void MakeDatabaseFileAtomically(const std::string& path, const std::string& what,
                                const std::function<void(const std::string& temp)>& make) {
  const std::string temp = path + "." + what + "-" + std::to_string(::getpid());
  RemoveDatabaseFiles(temp);
  try {
    make(temp);
  } catch (...) {
    RemoveDatabaseFiles(temp);
    throw;
  }
  std::error_code ec;
  fs::rename(temp, path, ec);
  if (ec) {
    RemoveDatabaseFiles(temp);
    throw InputError(path + ": cannot create the database: " + ec.message());
  }
}

std::optional<int64_t> DatabaseFileBytes(const std::string& path) {
  std::error_code ec;
  const uintmax_t main_bytes = fs::file_size(path, ec);
  if (ec) return std::nullopt;
  const uintmax_t wal_bytes = fs::file_size(path + "-wal", ec);
  return static_cast<int64_t>(main_bytes + (ec ? 0 : wal_bytes));
}

namespace {
std::string UniqueSuffix() {
  static std::atomic<unsigned> counter{0};
  std::ostringstream s;
  s << ".tmp-" << ::getpid() << "-" << counter++;
  return s.str();
}
}  // namespace

ScopedOutput::ScopedOutput(const std::string& final_path, Kind kind,
                           bool overwrite)
    : final_path_(final_path), kind_(kind), overwrite_(overwrite) {
  if (final_path.empty()) throw InputError("output path is empty");
  fs::path p(final_path);
  fs::path parent = p.parent_path();
  if (parent.empty()) parent = ".";
  std::error_code ec;
  if (!fs::is_directory(parent, ec)) {
    throw InputError(final_path + ": output folder " + parent.string() +
                     " does not exist");
  }
  if (::access(parent.c_str(), W_OK) != 0) {
    throw InputError(final_path + ": output folder " + parent.string() +
                     " is not writable");
  }
  if (fs::exists(p, ec) && !overwrite) {
    throw InputError(final_path +
                     ": already exists (refusing to overwrite; pass --overwrite)");
  }
  if (kind_ == Kind::kInPlaceDatabase) {
    temp_path_ = final_path;
    RemoveDatabaseFiles(final_path);
    if (fs::exists(p, ec)) {
      throw InputError(final_path + ": cannot replace the old file");
    }
    return;
  }
  temp_path_ = final_path + UniqueSuffix();
  if (kind_ == Kind::kDirectory) {
    if (!fs::create_directory(temp_path_, ec)) {
      throw InputError(final_path + ": cannot create folder " + temp_path_ +
                       ": " + ec.message());
    }
  }
}

ScopedOutput::~ScopedOutput() {
  if (committed_) return;
  if (kind_ == Kind::kInPlaceDatabase) {
    RemoveDatabaseFiles(temp_path_);
    return;
  }
  std::error_code ec;
  fs::remove_all(temp_path_, ec);
  // SQLite side files of a temporary database.
  fs::remove(temp_path_ + "-wal", ec);
  fs::remove(temp_path_ + "-shm", ec);
  fs::remove(temp_path_ + "-journal", ec);
}

void ScopedOutput::Commit() {
  THROW_CHECK(!committed_);
  if (kind_ == Kind::kInPlaceDatabase) {
    committed_ = true;
    return;
  }
  std::error_code ec;
  if (fs::exists(final_path_, ec)) {
    THROW_CHECK(overwrite_);
    fs::remove_all(final_path_, ec);
    if (ec) {
      throw InputError(final_path_ + ": cannot replace: " + ec.message());
    }
  }
  fs::rename(temp_path_, final_path_, ec);
  if (ec) {
    throw InputError(final_path_ + ": cannot move output into place: " +
                     ec.message());
  }
  committed_ = true;
}

bool PathExists(const std::string& path) {
  std::error_code ec;
  return fs::exists(path, ec);
}

bool IsDirectory(const std::string& path) {
  std::error_code ec;
  return fs::is_directory(path, ec);
}

bool IsRegularFile(const std::string& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

void WriteFileAtomically(const std::string& path, const std::string& text) {
  ScopedOutput out(path, ScopedOutput::Kind::kFile, /*overwrite=*/true);
  {
    std::ofstream f(out.temp_path(), std::ios::binary);
    f << text;
    f.close();
    if (!f) throw InputError(path + ": write failed");
  }
  out.Commit();
}

std::string ReadFileToString(const std::string& path) {
  if (IsDirectory(path)) throw InputError(path + ": is a folder, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw InputError(path + (PathExists(path) ? ": cannot be read"
                                              : ": no such file"));
  }
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw InputError(path + ": read error");
  return s.str();
}

std::string JoinPath(const std::string& base, const std::string& path) {
  if (path.empty() || path[0] == '/' || base.empty()) return path;
  return (fs::path(base) / path).string();
}

}  // namespace slamdb
