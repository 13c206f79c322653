#include "app/config.h"

#include <gtest/gtest.h>

#include "util/check.h"
#include "util/output_path.h"
#include "test_paths.h"

namespace slamdb {
namespace {

std::string ErrorOf(const std::string& text) {
  SlamdbConfig config;
  try {
    ApplyConfigYaml(text, "user.yaml", &config);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// The shipped file documents the defaults: it must list every key with the
// compiled-in value, so that reading it changes nothing and writing the
// defaults gives back the same values.
TEST(Config, ShippedFileEqualsCompiledDefaults) {
  const std::string path = std::string(SLAMDB_SOURCE_DIR) + "/config/slamdb.yaml";
  const SlamdbConfig loaded = LoadConfig(path);
  EXPECT_EQ(ConfigToYaml(loaded), ConfigToYaml(SlamdbConfig()));
  // Every key of the effective config appears in the shipped file.
  const std::string shipped = ReadFileToString(path);
  std::istringstream lines(ConfigToYaml(SlamdbConfig()));
  for (std::string line; std::getline(lines, line);) {
    const std::string key = line.substr(0, line.find(':') + 1);
    EXPECT_NE(shipped.find(key), std::string::npos) << key;
  }
}

TEST(Config, OverridesAndRoundTrips) {
  SlamdbConfig config;
  ApplyConfigYaml("features:\n  num_features: 2000\n  scale_factor: 1.25\n"
                  "database:\n  batch_ms: 50\n",
                  "user.yaml", &config);
  EXPECT_EQ(config.features.num_features, 2000);
  EXPECT_EQ(config.features.scale_factor, 1.25);
  EXPECT_EQ(config.database.batch_ms, 50);
  EXPECT_EQ(config.features.num_levels, OrbOptions().num_levels);
  SlamdbConfig reread;
  ApplyConfigYaml(ConfigToYaml(config), "effective.yaml", &reread);
  EXPECT_EQ(ConfigToYaml(reread), ConfigToYaml(config));
}

TEST(Config, ErrorsNameTheFileLineAndKey) {
  EXPECT_EQ(ErrorOf("features:\n  num_featurs: 10\n").rfind("user.yaml:2:", 0), 0u);
  EXPECT_NE(ErrorOf("features:\n  num_featurs: 10\n").find("num_featurs"),
            std::string::npos);
  EXPECT_NE(ErrorOf("tracking_typo:\n  a: 1\n").find("unknown section"),
            std::string::npos);
  EXPECT_NE(ErrorOf("features:\n  scale_factor: abc\n").find("user.yaml:2"),
            std::string::npos);
  EXPECT_NE(ErrorOf("features:\n  scale_factor: .nan\n").find("user.yaml"),
            std::string::npos);
  EXPECT_NE(ErrorOf("features:\n  scale_factor: 0.9\n").find("features: invalid"),
            std::string::npos);
  EXPECT_NE(ErrorOf("database:\n  batch_frames: 0\n").find("database: invalid"),
            std::string::npos);
  EXPECT_EQ(ErrorOf("features:\n  num_features: 800\n"), "");
}

TEST(Config, MissingFileIsAnInputError) {
  EXPECT_THROW(LoadConfig("/nonexistent/slamdb.yaml"), InputError);
}

}  // namespace
}  // namespace slamdb
