// Integration test of slamdb_db_bench on a real sequence: the table it
// prints is consistent with what it wrote, and it leaves no database behind.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "util/output_path.h"
#include "util/string_util.h"

#include "test_util.h"
#include "test_paths.h"

namespace slamdb {
namespace {

CommandResult RunBench(const std::string& args) {
  return RunCommand(std::string(SLAMDB_TOOLS_DIR) + "/slamdb_db_bench " + args + " 2>&1");
}

TEST(DbBenchTool, PrintsAConsistentTableAndCleansUp) {
  const std::string dataset = std::string(SLAMDB_SHARED_DATA_DIR) + "/vamr_desk";
  if (!IsDirectory(dataset)) GTEST_SKIP() << dataset << " is not available";
  const std::filesystem::path db_dir =
      std::filesystem::temp_directory_path() / ("slamdb_db_bench_test_" + std::to_string(getpid()));
  std::filesystem::create_directories(db_dir);
  const CommandResult result = RunBench("--dataset " + dataset +
                                     " --frames 6 --features 300,600 --db-dir " +
                                     db_dir.string());
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_TRUE(std::filesystem::is_empty(db_dir)) << "temporary databases left in " << db_dir;
  std::filesystem::remove_all(db_dir);

  std::istringstream lines(result.output);
  std::string line;
  std::vector<std::vector<std::string>> rows;
  while (std::getline(lines, line)) {
    const std::vector<std::string> fields = SplitFields(line, " ");
    if (fields.size() == 11 && ParseInt(fields[0])) rows.push_back(fields);
  }
  ASSERT_EQ(rows.size(), 2u) << result.output;
  for (size_t i = 0; i < rows.size(); ++i) {
    SCOPED_TRACE(result.output);
    const auto& r = rows[i];
    EXPECT_EQ(r[0], i == 0 ? "300" : "600");
    const double keypoints = ParseFiniteDouble(r[1]).value_or(-1);
    EXPECT_GT(keypoints, 0);
    EXPECT_LE(keypoints, *ParseFiniteDouble(r[0]));
    for (int col = 2; col <= 10; ++col) EXPECT_GE(ParseFiniteDouble(r[col]).value_or(-1), 0);
    const long long commits = ParseInt(r[7]).value_or(0);
    EXPECT_GE(commits, 1);
    EXPECT_LE(commits, 6);  // Only frames go through the writer: one commit each at most.
    // Every frame stores 24 + 32 bytes per keypoint at least, in both files.
    EXPECT_GE(*ParseFiniteDouble(r[8]), 56 * keypoints);
    EXPECT_GE(*ParseFiniteDouble(r[10]), 56 * keypoints);
  }
}

TEST(DbBenchTool, MissingDatasetIsAnInputError) {
  const std::string missing = "/nonexistent/slamdb_dataset";
  const CommandResult result = RunBench("--dataset " + missing);
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_THAT(result.output, ::testing::HasSubstr(missing));
}

TEST(DbBenchTool, BadFeatureListIsAUsageError) {
  const CommandResult result = RunBench("--dataset . --features 1000,lots");
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_THAT(result.output, ::testing::HasSubstr("lots"));
}

}  // namespace
}  // namespace slamdb
