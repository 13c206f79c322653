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

const std::filesystem::path& Dir() {
  static const std::filesystem::path dir = [] {
    const auto d = std::filesystem::temp_directory_path() /
                   ("slamdb_dataset_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d / "images");
    std::ofstream(d / "images" / "a.png") << "x";
    std::ofstream(d / "images" / "b.png") << "x";
    return d;
  }();
  return dir;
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
