// Test helpers for the io tests: a temporary folder removed at scope exit
// and file writing. Test code only.
#pragma once

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "util/check.h"

namespace slamdb {
namespace testing_util {

// Creates a fresh, empty folder under the system temp folder; removes it
// with its contents on destruction.
class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    const ::testing::TestInfo* info =
        ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = "slamdb_io_";
    if (info != nullptr) name += std::string(info->name()) + "_";
    name += std::to_string(::getpid()) + "_" + std::to_string(counter++);
    path_ = (std::filesystem::temp_directory_path() / name).string();
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::string& path() const { return path_; }
  // `relative` inside the folder.
  std::string Path(const std::string& relative) const {
    return path_ + "/" + relative;
  }
  // Writes `contents` to `relative` (creating parent folders); returns the
  // full path.
  std::string Write(const std::string& relative,
                    const std::string& contents) const {
    const std::string p = Path(relative);
    std::filesystem::create_directories(std::filesystem::path(p).parent_path());
    std::ofstream(p, std::ios::binary) << contents;
    return p;
  }

 private:
  std::string path_;
};

// The message of the InputError thrown by f(), or "" when none is thrown
// (other exceptions propagate and fail the test).
template <typename F>
std::string InputErrorOf(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace testing_util
}  // namespace slamdb
