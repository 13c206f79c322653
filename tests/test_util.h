// Helpers shared by the integration tests in tests/.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace slamdb {

struct CommandResult {
  int exit_code = -1;  // -1 when the command did not exit normally.
  std::string output;  // What it printed on stdout (add 2>&1 for stderr).
};

// Runs `command` with /bin/sh and captures its standard output.
inline CommandResult RunCommand(const std::string& command) {
  CommandResult result;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  char buffer[4096];
  size_t n;
  while ((n = fread(buffer, 1, sizeof(buffer), pipe)) > 0) result.output.append(buffer, n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

}  // namespace slamdb
