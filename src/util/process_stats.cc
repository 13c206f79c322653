#include "util/process_stats.h"

#include <fstream>
#include <iterator>

#include "util/string_util.h"

namespace slamdb {

namespace {

// The whole of a /proc file (their size reads as 0, so no seek); nullopt when
// it cannot be opened.
std::optional<std::string> ReadProcFile(const char* path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::string text(std::istreambuf_iterator<char>(in), {});
  if (in.bad()) return std::nullopt;
  return text;
}

// The number of the line "key: NUMBER[ unit]" in `text`; nullopt when there
// is no such line or its value is not a non-negative integer.
std::optional<int64_t> ProcField(std::string_view text, std::string_view key,
                                 std::string_view unit) {
  size_t at = 0;
  while (at < text.size()) {
    size_t end = text.find('\n', at);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(at, end - at);
    at = end + 1;
    if (line.size() <= key.size() || line.compare(0, key.size(), key) != 0 ||
        line[key.size()] != ':') {
      continue;
    }
    std::string_view value = line.substr(key.size() + 1);
    const std::string trimmed = Trim(value);
    value = trimmed;
    if (!unit.empty() && EndsWith(value, unit)) value.remove_suffix(unit.size());
    const std::optional<long long> n = ParseInt(value);
    if (!n || *n < 0) return std::nullopt;
    return static_cast<int64_t>(*n);
  }
  return std::nullopt;
}

}  // namespace

std::optional<ProcessMemory> ParseProcStatus(std::string_view text) {
  const std::optional<int64_t> hwm_kb = ProcField(text, "VmHWM", "kB");
  if (!hwm_kb) return std::nullopt;
  ProcessMemory m;
  m.peak_rss_bytes = *hwm_kb * 1024;
  m.rss_bytes = ProcField(text, "VmRSS", "kB").value_or(0) * 1024;
  return m;
}

std::optional<ProcessMemory> ReadProcessMemory() {
  const std::optional<std::string> text = ReadProcFile("/proc/self/status");
  if (!text) return std::nullopt;
  return ParseProcStatus(*text);
}

bool ResetPeakRss() {
  std::ofstream out("/proc/self/clear_refs");
  if (!out) return false;
  out << "5";
  out.flush();
  return static_cast<bool>(out);
}

std::optional<ProcessIo> ParseProcIo(std::string_view text) {
  const std::optional<int64_t> write_bytes = ProcField(text, "write_bytes", "");
  if (!write_bytes) return std::nullopt;
  ProcessIo io;
  io.write_bytes = *write_bytes;
  io.rchar = ProcField(text, "rchar", "").value_or(0);
  io.wchar = ProcField(text, "wchar", "").value_or(0);
  io.read_bytes = ProcField(text, "read_bytes", "").value_or(0);
  io.cancelled_write_bytes = ProcField(text, "cancelled_write_bytes", "").value_or(0);
  return io;
}

std::optional<ProcessIo> ReadProcessIo() {
  const std::optional<std::string> text = ReadProcFile("/proc/self/io");
  if (!text) return std::nullopt;
  return ParseProcIo(*text);
}

}  // namespace slamdb
