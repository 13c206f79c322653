#include "util/log.h"
#include "util/mutex.h"

#include <cstdio>

#include <unistd.h>

namespace slamdb {

namespace {

struct LogState {
  Mutex mutex;
  LogLevel level GUARDED_BY(mutex) = LogLevel::kWarning;
  std::string program GUARDED_BY(mutex) = "slamdb";
  std::string status GUARDED_BY(mutex);  // Shown when non-empty (terminal only).
  // On a terminal the status line is redrawn in place; elsewhere (a pipe,
  // a CI log) each status is a line of its own, with no control codes.
  bool terminal = isatty(STDERR_FILENO) != 0;
};

LogState& State() {
  static LogState state;
  return state;
}

// "\r" + erase to the end of the line (ANSI EL).
constexpr char kClearLine[] = "\r\033[K";

}  // namespace

bool ParseLogLevel(const std::string& text, LogLevel* level) {
  for (LogLevel l : {LogLevel::kError, LogLevel::kWarning, LogLevel::kInfo,
                     LogLevel::kDebug}) {
    if (text == ToString(l)) {
      *level = l;
      return true;
    }
  }
  return false;
}

const char* ToString(LogLevel level) {
  switch (level) {
    case LogLevel::kError: return "error";
    case LogLevel::kWarning: return "warning";
    case LogLevel::kInfo: return "info";
    case LogLevel::kDebug: return "debug";
  }
  return "?";
}

void SetLogLevel(LogLevel level) {
  MutexLock lock(&State().mutex);
  State().level = level;
}

void SetLogProgram(const std::string& program) {
  MutexLock lock(&State().mutex);
  State().program = program;
}

bool LogEnabled(LogLevel level) {
  MutexLock lock(&State().mutex);
  return level <= State().level;
}

void Log(LogLevel level, const std::string& message) {
  LogState& s = State();
  MutexLock lock(&s.mutex);
  if (level > s.level) return;
  if (!s.status.empty()) std::fputs(kClearLine, stderr);
  std::fprintf(stderr, "%s: %s: %s\n", s.program.c_str(), ToString(level),
               message.c_str());
  if (!s.status.empty()) std::fprintf(stderr, "%s", s.status.c_str());
  std::fflush(stderr);
}

bool StderrIsTerminal() {
  MutexLock lock(&State().mutex);
  return State().terminal;
}

void SetStatusLine(const std::string& text) {
  LogState& s = State();
  MutexLock lock(&s.mutex);
  if (!s.terminal) {
    std::fprintf(stderr, "%s\n", text.c_str());
    std::fflush(stderr);
    return;
  }
  s.status = text;
  std::fprintf(stderr, "%s%s", kClearLine, text.c_str());
  std::fflush(stderr);
}

void ClearStatusLine() {
  LogState& s = State();
  MutexLock lock(&s.mutex);
  if (s.status.empty()) return;
  s.status.clear();
  std::fputs("\n", stderr);
  std::fflush(stderr);
}

}  // namespace slamdb
