// Leveled messages to stderr, and the one status line a tool may keep at the
// bottom of a terminal (slamdb_run's progress display).
//
// A message at or below the current level is written as one line,
// "PROGRAM: LEVEL: text"; while a status line is shown, it is cleared
// first and drawn again after, so the two never interleave. Errors that end
// a tool are not logged here: RunTool prints them (app/cli.h).
//
// Thread safety: every function may be called from any thread.
#pragma once

#include <string>

namespace slamdb {

enum class LogLevel { kError = 0, kWarning = 1, kInfo = 2, kDebug = 3 };

// "error", "warning", "info", "debug"; false for anything else.
bool ParseLogLevel(const std::string& text, LogLevel* level);
const char* ToString(LogLevel level);

// Defaults: level warning, program "slamdb".
void SetLogLevel(LogLevel level);
void SetLogProgram(const std::string& program);
bool LogEnabled(LogLevel level);

void Log(LogLevel level, const std::string& message);
inline void LogWarning(const std::string& m) { Log(LogLevel::kWarning, m); }
inline void LogInfo(const std::string& m) { Log(LogLevel::kInfo, m); }
inline void LogDebug(const std::string& m) { Log(LogLevel::kDebug, m); }

// On a terminal, replaces the status line (drawn in place, no newline);
// ClearStatusLine ends it (the last text stays, followed by a newline).
// When stderr is not a terminal each call writes `text` as a line.
bool StderrIsTerminal();
void SetStatusLine(const std::string& text);
void ClearStatusLine();

}  // namespace slamdb
