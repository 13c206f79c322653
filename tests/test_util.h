// Helpers shared by the integration tests in tests/.
#pragma once

#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>

#include "test_paths.h"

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

// Runs tools/NAME (of the build being tested) with `args`; stdout and
// stderr together.
inline CommandResult RunSlamdbTool(const std::string& name, const std::string& args) {
  return RunCommand(std::string(SLAMDB_TOOLS_DIR) + "/" + name + " " + args + " 2>&1");
}

// The number after "key": in a JSON document such as --summary-json's (NaN
// when the key is absent).
inline double JsonNumber(const std::string& text, const std::string& key) {
  const size_t at = text.find("\"" + key + "\":");
  if (at == std::string::npos) return NAN;
  return std::stod(text.substr(at + key.size() + 3));
}

inline std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace slamdb
