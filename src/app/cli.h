// Command-line plumbing shared by the tools in tools/: a flag parser over
// CLI11 and the error funnel that turns exceptions into one line on stderr
// and a non-zero exit code.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace slamdb {

class HelpFormatter;  // cli.cc

// Usage errors (unknown flag, missing value, a flag without the flag it
// needs) are thrown as UsageError; the funnel prints them in one line and
// exits 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The tools' flags, parsed by CLI11 (CLI::App), which also writes the --help
// text from the declarations. Parses "--name value", "--name=value" and
// boolean "--flag"; flags must be declared, unknown ones are usage errors;
// repeated options keep all values. Declaring a name twice, or asking for an
// undeclared one, is a bug (CheckError). Not copyable; one Parse() per
// parser.
class ArgParser {
 public:
  // `description`: what the tool does, one paragraph; the head of --help.
  ArgParser(std::string program, std::string description);
  ~ArgParser();
  ArgParser(const ArgParser&) = delete;
  ArgParser& operator=(const ArgParser&) = delete;

  void AddFlag(const std::string& name, const std::string& help);     // bool
  void AddOption(const std::string& name, const std::string& help);   // value
  // Both names must be declared first. Checked by Parse() (UsageError) and
  // said in --help.
  // --name without --other is a usage error.
  void Needs(const std::string& name, const std::string& other);
  // --a together with --b is a usage error.
  void Excludes(const std::string& a, const std::string& b);
  // The option must be given (also said in --help).
  void Required(const std::string& name);

  // Throws UsageError. --help is not an error: Has("help") is then true and
  // the other checks (unknown flags, needs, excludes, required) are skipped.
  void Parse(int argc, char** argv);
  // Parse(), then print Usage() to stdout when --help was given; returns
  // false in that case (the tool then exits 0).
  bool ParseOrPrintHelp(int argc, char** argv);

  bool Has(const std::string& name) const;
  std::string Get(const std::string& name) const;  // UsageError if missing.
  std::optional<std::string> GetOptional(const std::string& name) const;
  std::vector<std::string> GetAll(const std::string& name) const;
  double GetDouble(const std::string& name, double default_value) const;
  int GetInt(const std::string& name, int default_value) const;
  // The --help text: description, usage line, every flag with its help.
  std::string Usage() const;
  // The command line as one string (stored in the database's runs table).
  const std::string& command_line() const { return command_line_; }

 private:
  CLI::Option* Find(const std::string& name) const;

  std::unique_ptr<CLI::App> app_;
  std::shared_ptr<HelpFormatter> formatter_;  // Shared with app_.
  std::map<std::string, CLI::Option*> options_;  // Owned by app_; no "help".
  bool help_given_ = false;
  std::string command_line_;
};

// Names log messages after `program` and sets the level of a --log-level
// option if given (UsageError for an unknown level).
void ApplyLogOptions(const std::string& program, const ArgParser& args);

// Runs `body`; returns its exit code, or prints "PROGRAM: error: MESSAGE" and
// returns 1 (InputError, runtime errors), 2 (UsageError) or 3 (CheckError:
// a bug in slamdb).
int RunTool(const std::string& program, const std::function<int()>& body);

// A "FIRST:LAST" flag value with 0 <= FIRST <= LAST (e.g. --frames 0:389);
// throws UsageError naming `flag` otherwise.
std::pair<int64_t, int64_t> ParseIndexRange(const std::string& text, const std::string& flag);

}  // namespace slamdb
