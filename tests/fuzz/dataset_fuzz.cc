// libFuzzer target: the dataset list and camera file readers on arbitrary
// text, through the files a user would give (rgb.txt next to an image, a
// camera.yaml). Bad input must throw InputError, never crash.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "io/camera_file.h"
#include "io/dataset.h"
#include "util/check.h"

namespace {

// The folder the inputs are written to, removed when the fuzzer exits
// (libFuzzer ends with exit(), which runs static destructors).
class FuzzDir {
 public:
  FuzzDir()
      : path_(std::filesystem::temp_directory_path() /
              ("slamdb_dataset_fuzz_" + std::to_string(::getpid()))) {
    std::filesystem::create_directories(path_ / "images");
    std::ofstream(path_ / "images" / "a.png") << "x";
    std::ofstream(path_ / "images" / "b.png") << "x";
  }
  ~FuzzDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

const std::filesystem::path& Dir() {
  static const FuzzDir dir;
  return dir.path();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const auto& dir = Dir();
  std::ofstream(dir / "rgb.txt", std::ios::binary | std::ios::trunc) << text;
  std::ofstream(dir / "camera.yaml", std::ios::binary | std::ios::trunc) << text;
  try {
    slamdb::OpenDataset(dir.string());
  } catch (const slamdb::InputError&) {
  }
  try {
    slamdb::LoadCameraFile((dir / "camera.yaml").string());
  } catch (const slamdb::InputError&) {
  }
  return 0;
}
