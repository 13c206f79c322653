#include "app/run_summary.h"

#include <gtest/gtest.h>

#include <string>

#include "util/yaml.h"

namespace slamdb {
namespace {

// The --summary-json document, read back (JSON is YAML's flow mapping).
YamlNode SummaryJson(const RunSummary& s) { return ParseYaml(RunSummaryJson(s), "summary"); }

TEST(RunSummary, MemoryAndDiskFiguresAreFlatFieldsPerFrame) {
  RunSummary s;
  s.frames = 200;
  s.peak_rss_bytes = 412000000;
  s.db_bytes = 13100000;
  s.write_bytes = 83840000;
  const YamlNode j = SummaryJson(s);
  EXPECT_EQ(j.GetDouble("peak_rss_bytes"), 412000000);
  EXPECT_EQ(j.GetDouble("db_bytes"), 13100000);
  EXPECT_DOUBLE_EQ(j.GetDouble("db_bytes_per_frame"), 65500);
  EXPECT_EQ(j.GetDouble("write_bytes"), 83840000);
  EXPECT_DOUBLE_EQ(j.GetDouble("write_bytes_per_frame"), 419200);
  EXPECT_DOUBLE_EQ(j.GetDouble("write_amplification"), 6.4);
  testing::internal::CaptureStdout();
  PrintRunSummary(s);
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_NE(out.find("memory/disk    peak RSS 412 MB; database 13.1 MB (65.5 KB per frame); "
                     "written 83.8 MB (419.2 KB per frame, 6.4x the file)\n"),
            std::string::npos)
      << out;
}

TEST(RunSummary, MemoryAndDiskFiguresNotMeasuredAreNull) {
  RunSummary s;
  s.frames = 10;
  s.db_bytes = 5000;  // /proc unreadable: no RSS, no writes.
  const YamlNode j = SummaryJson(s);
  for (const char* key : {"peak_rss_bytes", "write_bytes", "write_bytes_per_frame",
                          "write_amplification"}) {
    ASSERT_TRUE(j.Has(key)) << key;
    EXPECT_EQ(j.GetString(key), "null") << key;
  }
  EXPECT_DOUBLE_EQ(j.GetDouble("db_bytes_per_frame"), 500);
  s.frames = 0;  // No frames: nothing per frame.
  EXPECT_EQ(SummaryJson(s).GetString("db_bytes_per_frame"), "null");
  testing::internal::CaptureStdout();
  PrintRunSummary(s);
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_NE(out.find("memory/disk    peak RSS n/a; database 5.0 KB (n/a per frame); written n/a"),
            std::string::npos)
      << out;
}

TEST(RunSummary, MeasureRunResourcesReadsTheFileAndTheLiveProcess) {
  RunSummary s;
  MeasureRunResources("/nonexistent/run.db", nullptr, &s);
  EXPECT_FALSE(s.db_bytes.has_value());  // No file: left out, no throw.
  if (ReadProcessMemory()) {
    ASSERT_TRUE(s.peak_rss_bytes.has_value());
    EXPECT_GT(*s.peak_rss_bytes, 0);
  }
  if (const std::optional<ProcessIo> now = ReadProcessIo()) {
    ProcessIo start = *now;
    MeasureRunResources("/nonexistent/run.db", &start, &s);
    ASSERT_TRUE(s.write_bytes.has_value());
    EXPECT_GE(*s.write_bytes, 0);  // Since `start`, not since the process started.
    EXPECT_LE(*s.write_bytes, now->write_bytes);
  }
}

}  // namespace
}  // namespace slamdb
