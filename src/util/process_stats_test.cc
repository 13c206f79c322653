#include "util/process_stats.h"

#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "util/output_path.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;

// Lines of a real /proc/self/status (Linux 6.x), abridged.
constexpr char kStatus[] =
    "Name:\tslamdb_run\n"
    "State:\tR (running)\n"
    "VmPeak:\t 1893420 kB\n"
    "VmSize:\t 1761268 kB\n"
    "VmHWM:\t  421904 kB\n"
    "VmRSS:\t  398112 kB\n"
    "RssAnon:\t  371200 kB\n"
    "Threads:\t5\n";

// A real /proc/self/io.
constexpr char kIo[] =
    "rchar: 1685838\n"
    "wchar: 50001697\n"
    "syscr: 668\n"
    "syscw: 30\n"
    "read_bytes: 2568192\n"
    "write_bytes: 50008064\n"
    "cancelled_write_bytes: 4096\n";

TEST(ProcessStats, ParsesStatusInKilobytes) {
  const std::optional<ProcessMemory> m = ParseProcStatus(kStatus);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->peak_rss_bytes, 421904LL * 1024);  // VmHWM, not VmPeak (virtual).
  EXPECT_EQ(m->rss_bytes, 398112LL * 1024);
}

TEST(ProcessStats, StatusWithoutAWellFormedHighWaterMarkGivesNothing) {
  EXPECT_FALSE(ParseProcStatus(""));
  EXPECT_FALSE(ParseProcStatus("Name:\tx\nVmPeak:\t 100 kB\nVmRSS:\t 50 kB\n"));
  EXPECT_FALSE(ParseProcStatus("VmHWM:\t  lots kB\n"));
  EXPECT_FALSE(ParseProcStatus("VmHWM:\t  -5 kB\n"));
  // No VmRSS: the peak alone.
  const std::optional<ProcessMemory> m = ParseProcStatus("VmHWM:\t 7 kB");
  ASSERT_TRUE(m);
  EXPECT_EQ(m->peak_rss_bytes, 7 * 1024);
  EXPECT_EQ(m->rss_bytes, 0);
}

TEST(ProcessStats, ParsesIoCounters) {
  const std::optional<ProcessIo> io = ParseProcIo(kIo);
  ASSERT_TRUE(io);
  EXPECT_EQ(io->rchar, 1685838);
  EXPECT_EQ(io->wchar, 50001697);
  EXPECT_EQ(io->read_bytes, 2568192);
  EXPECT_EQ(io->write_bytes, 50008064);  // Not cancelled_write_bytes' line.
  EXPECT_EQ(io->cancelled_write_bytes, 4096);
  EXPECT_FALSE(ParseProcIo("rchar: 1\nwchar: 2\n"));
  EXPECT_FALSE(ParseProcIo("write_bytes: 12x\n"));
  EXPECT_FALSE(ParseProcIo("cancelled_write_bytes: 5\n"));
}

TEST(ProcessStats, LiveProcessHasResidentMemoryAndItsPeakFollowsAnAllocation) {
  if (!fs::exists("/proc/self/status")) GTEST_SKIP() << "no /proc";
  const std::optional<ProcessMemory> before = ReadProcessMemory();
  ASSERT_TRUE(before);
  EXPECT_GT(before->rss_bytes, 0);
  EXPECT_GE(before->peak_rss_bytes, before->rss_bytes);
  constexpr size_t kBytes = 64 << 20;
  {
    // mmap, not new[]: munmap gives the pages back at once, also under ASan,
    // whose allocator keeps freed blocks in quarantine.
    void* block = mmap(nullptr, kBytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS,
                       -1, 0);
    ASSERT_NE(block, MAP_FAILED);
    std::memset(block, 1, kBytes);  // Touched, so resident.
    asm volatile("" : : "r"(block) : "memory");
    const std::optional<ProcessMemory> during = ReadProcessMemory();
    munmap(block, kBytes);
    ASSERT_TRUE(during);
    EXPECT_GE(during->peak_rss_bytes, before->rss_bytes + (60 << 20));
  }
  if (!ResetPeakRss()) GTEST_SKIP() << "cannot reset VmHWM here";
  const std::optional<ProcessMemory> after = ReadProcessMemory();
  ASSERT_TRUE(after);
  // The block is unmapped.
  EXPECT_LT(after->peak_rss_bytes, before->rss_bytes + (32 << 20));
}

TEST(ProcessStats, LiveProcessCountsWhatItWrites) {
  if (!fs::exists("/proc/self/io")) GTEST_SKIP() << "no /proc/self/io";
  const std::optional<ProcessIo> before = ReadProcessIo();
  ASSERT_TRUE(before);
  const std::string path =
      (fs::temp_directory_path() / ("process_stats_test_" + std::to_string(::getpid()))).string();
  {
    std::ofstream out(path, std::ios::binary);
    const std::string block(1 << 20, 'x');
    for (int i = 0; i < 4; ++i) out.write(block.data(), block.size());
  }
  const std::optional<ProcessIo> after = ReadProcessIo();
  fs::remove(path);
  ASSERT_TRUE(after);
  EXPECT_GE(after->wchar - before->wchar, 4 << 20);
  // Storage writes are counted when pages are dirtied (none on tmpfs).
  EXPECT_GE(after->write_bytes, before->write_bytes);
}

TEST(ProcessStats, DatabaseFileBytesAddsTheWriteAheadLog) {
  const std::string path =
      (fs::temp_directory_path() / ("process_stats_db_" + std::to_string(::getpid()))).string();
  RemoveDatabaseFiles(path);
  EXPECT_FALSE(DatabaseFileBytes(path));
  std::ofstream(path, std::ios::binary) << std::string(1000, 'a');
  EXPECT_EQ(DatabaseFileBytes(path), 1000);
  std::ofstream(path + "-wal", std::ios::binary) << std::string(300, 'b');
  std::ofstream(path + "-shm", std::ios::binary) << std::string(50, 'c');  // Not counted.
  EXPECT_EQ(DatabaseFileBytes(path), 1300);
  RemoveDatabaseFiles(path);
}

}  // namespace
}  // namespace slamdb
