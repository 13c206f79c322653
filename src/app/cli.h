// Command-line plumbing shared by the tools in tools/: a small flag parser and
// the error funnel that turns exceptions into one line on stderr and a
// non-zero exit code.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace slamdb {

// Usage errors (unknown flag, missing value) are thrown as UsageError; the
// funnel prints them with the tool's usage text and exits 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Parses "--name value", "--name=value" and boolean "--flag". Flags must be
// declared; unknown ones are usage errors. Repeated flags keep all values.
class ArgParser {
 public:
  ArgParser(std::string program, std::string usage);

  void AddFlag(const std::string& name, const std::string& help);     // bool
  void AddOption(const std::string& name, const std::string& help);   // value

  void Parse(int argc, char** argv);
  // Parse(), then print Usage() to stdout when --help was given; returns
  // false in that case (the tool then exits 0).
  bool ParseOrPrintHelp(int argc, char** argv);

  bool Has(const std::string& name) const;
  std::string Get(const std::string& name) const;  // Throws if missing.
  std::optional<std::string> GetOptional(const std::string& name) const;
  std::vector<std::string> GetAll(const std::string& name) const;
  double GetDouble(const std::string& name, double default_value) const;
  int GetInt(const std::string& name, int default_value) const;
  std::string Usage() const;
  // The command line as one string (stored in the database's runs table).
  const std::string& command_line() const { return command_line_; }

 private:
  std::string program_;
  std::string usage_;
  std::map<std::string, std::pair<bool, std::string>> decl_;  // name -> (takes value, help)
  std::map<std::string, std::vector<std::string>> values_;
  std::string command_line_;
};

// Names log messages after `program` and sets the level of a --log-level
// option if given (UsageError for an unknown level).
void ApplyLogOptions(const std::string& program, const ArgParser& args);

// Runs `body`; returns its exit code, or prints "PROGRAM: error: MESSAGE" and
// returns 1 (InputError, runtime errors), 2 (UsageError) or 3 (CheckError:
// a bug in slamdb).
int RunTool(const std::string& program, const std::function<int()>& body);

}  // namespace slamdb
