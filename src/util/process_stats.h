// What this process costs the machine, from Linux's /proc: its peak resident
// memory (/proc/self/status) and the bytes it read and wrote (/proc/self/io).
// The parsers take the file's text, so they are testable on samples; the
// readers return nullopt where /proc is absent or unreadable (another OS, a
// locked-down container) so callers leave the figures out instead of failing.
//
// Thread safety: pure functions; the readers read files only.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace slamdb {

// Resident set size, from /proc/self/status.
struct ProcessMemory {
  int64_t peak_rss_bytes = 0;  // VmHWM: the high-water mark.
  int64_t rss_bytes = 0;       // VmRSS: now (0 when the text lacks it).
};

// The text of /proc/PID/status -> its VmHWM and VmRSS (given in kB there);
// nullopt without a well-formed VmHWM line.
std::optional<ProcessMemory> ParseProcStatus(std::string_view text);
std::optional<ProcessMemory> ReadProcessMemory();

// Resets this process's VmHWM to its current RSS (writes "5" to
// /proc/self/clear_refs, Linux >= 4.0), so a later ReadProcessMemory gives
// the peak since now; false when that is not possible.
bool ResetPeakRss();

// I/O counters, from /proc/self/io (all bytes since the process started).
struct ProcessIo {
  int64_t rchar = 0, wchar = 0;  // Passed to read() / write() and kin.
  int64_t read_bytes = 0;        // Fetched from storage.
  // Sent (or to be sent, counted when a page is dirtied) to storage; 0 on
  // tmpfs. cancelled_write_bytes: of those, dropped again because the file
  // was truncated or deleted before writeback.
  int64_t write_bytes = 0, cancelled_write_bytes = 0;
};

// The text of /proc/PID/io -> its counters (those absent are 0); nullopt
// without a well-formed write_bytes line.
std::optional<ProcessIo> ParseProcIo(std::string_view text);
std::optional<ProcessIo> ReadProcessIo();

}  // namespace slamdb
