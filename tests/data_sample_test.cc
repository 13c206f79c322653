// The sample sequence shipped in data/ must be exactly what the project's own
// generator renders today (the README demo runs on it): re-render it with the
// command recorded in its README.txt and compare every file byte for byte.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "util/output_path.h"
#include "util/string_util.h"
#include "test_paths.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;

TEST(DataSample, ShippedSequenceIsWhatSlamdbSynthRenders) {
  const fs::path sample = fs::path(SLAMDB_SOURCE_DIR) / "data" / "synth_room";
  ASSERT_TRUE(fs::is_directory(sample));
  // "Made by: ./build/tools/slamdb_synth --out data/synth_room ARGS".
  const std::string readme = ReadFileToString((sample / "README.txt").string());
  const std::string marker = "--out data/synth_room";
  const size_t at = readme.find(marker);
  ASSERT_NE(at, std::string::npos);
  const std::string args = Trim(readme.substr(at + marker.size(),
                                              readme.find('\n', at) - at - marker.size()));
  const fs::path out = fs::temp_directory_path() /
                       ("slamdb_data_sample_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const std::string command = std::string(SLAMDB_TOOLS_DIR) +
                              "/slamdb_synth --out " + out.string() + " " + args +
                              " > /dev/null";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  int compared = 0;
  for (const auto& entry : fs::recursive_directory_iterator(sample)) {
    if (!entry.is_regular_file()) continue;
    const fs::path rel = fs::relative(entry.path(), sample);
    if (rel == "README.txt") continue;  // Names the output folder.
    ASSERT_TRUE(fs::exists(out / rel)) << rel;
    EXPECT_EQ(ReadFileToString(entry.path().string()),
              ReadFileToString((out / rel).string()))
        << rel << " differs from a fresh render";
    ++compared;
  }
  EXPECT_GT(compared, 150);
  fs::remove_all(out);
}

}  // namespace
}  // namespace slamdb
