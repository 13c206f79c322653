#include "app/cli.h"

#include <CLI/CLI.hpp>
#include <glog/logging.h>

#include <cstdio>
#include <iostream>
#include <sstream>

#include "util/check.h"
#include "util/log.h"
#include "util/string_util.h"

namespace slamdb {

namespace {

// Help lines are at most this wide; option help starts at kHelpColumn.
constexpr size_t kHelpWidth = 100;
constexpr size_t kHelpColumn = 30;

// Greedy word wrap at `width` columns; keeps the text's own line breaks.
// (CLI11 2.1.2's formatter does not wrap: it prints each description on one
// line, however long.)
std::string Wrap(const std::string& text, size_t width) {
  std::string out;
  std::istringstream lines(text);
  std::string line;
  bool first_line = true;
  while (std::getline(lines, line)) {
    if (!first_line) out += '\n';
    first_line = false;
    std::istringstream words(line);
    std::string word;
    size_t column = 0;
    while (words >> word) {
      if (column > 0 && column + 1 + word.size() > width) {
        out += '\n';
        column = 0;
      } else if (column > 0) {
        out += ' ';
        ++column;
      }
      out += word;
      column += word.size();
    }
  }
  return out;
}

std::string JoinFlags(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& name : names) out += (out.empty() ? "--" : ", --") + name;
  return out;
}

}  // namespace

// CLI11's formatter with the descriptions wrapped and "Needs"/"Excludes"
// said after the description, in declaration order. (The stock formatter
// prints them in the name column, ordered by Option pointer, which need not
// be the same in two runs; the generated docs/tools_reference.md must be.)
class HelpFormatter : public CLI::Formatter {
 public:
  HelpFormatter() { column_width(kHelpColumn); }

  std::string make_description(const CLI::App* app) const override {
    const std::string desc = app->get_description();
    return desc.empty() ? std::string() : Wrap(desc, kHelpWidth) + "\n\n";
  }

  std::string make_option_opts(const CLI::Option* opt) const override {
    std::string out;
    if (opt->get_type_size() != 0) out += " " + opt->get_type_name();
    if (opt->get_required()) out += " REQUIRED";
    return out;
  }

  std::string make_option_desc(const CLI::Option* opt) const override {
    std::string desc = opt->get_description();
    auto say = [&](const char* verb, const std::map<const CLI::Option*,
                                                    std::vector<std::string>>& m) {
      auto it = m.find(opt);
      if (it == m.end()) return;
      if (!desc.empty()) desc += desc.back() == '.' ? " " : ". ";
      desc += std::string(verb) + " " + JoinFlags(it->second) + ".";
    };
    say("Needs", needs_);
    say("Excludes", excludes_);
    return Wrap(desc, kHelpWidth - kHelpColumn);
  }

  void AddNeeds(const CLI::Option* opt, const std::string& other) {
    needs_[opt].push_back(other);
  }
  void AddExcludes(const CLI::Option* opt, const std::string& other) {
    excludes_[opt].push_back(other);
  }

 private:
  std::map<const CLI::Option*, std::vector<std::string>> needs_;
  std::map<const CLI::Option*, std::vector<std::string>> excludes_;
};

ArgParser::ArgParser(std::string program, std::string description)
    : app_(std::make_unique<CLI::App>(std::move(description), std::move(program))),
      formatter_(std::make_shared<HelpFormatter>()) {
  app_->formatter(formatter_);
  app_->set_help_flag("-h,--help", "print this help and exit");
}

ArgParser::~ArgParser() = default;

void ArgParser::AddFlag(const std::string& name, const std::string& help) {
  THROW_CHECK_MSG(name != "help" && !options_.count(name),
                  "option --" << name << " declared twice");
  // "--flag=value" stays an error, as "--flag value" is.
  options_[name] = app_->add_flag("--" + name, help)->disable_flag_override();
}

void ArgParser::AddOption(const std::string& name, const std::string& help) {
  THROW_CHECK_MSG(name != "help" && !options_.count(name),
                  "option --" << name << " declared twice");
  options_[name] = app_->add_option("--" + name, help)
                       ->type_name("VALUE")
                       ->expected(1)
                       ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

void ArgParser::Needs(const std::string& name, const std::string& other) {
  CLI::Option* opt = Find(name);
  opt->needs(Find(other));
  formatter_->AddNeeds(opt, other);
}

void ArgParser::Excludes(const std::string& a, const std::string& b) {
  CLI::Option* opt_a = Find(a);
  CLI::Option* opt_b = Find(b);
  opt_a->excludes(opt_b);  // Both ways.
  formatter_->AddExcludes(opt_a, b);
  formatter_->AddExcludes(opt_b, a);
}

void ArgParser::Required(const std::string& name) { Find(name)->required(); }

CLI::Option* ArgParser::Find(const std::string& name) const {
  auto it = options_.find(name);
  THROW_CHECK_MSG(it != options_.end(), "undeclared option " << name);
  return it->second;
}

void ArgParser::Parse(int argc, char** argv) {
  for (int i = 0; i < argc; ++i) {
    if (i) command_line_ += ' ';
    command_line_ += argv[i];
  }
  try {
    app_->parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    help_given_ = true;
  } catch (const CLI::ParseError& e) {
    throw UsageError(e.what());
  }
}

bool ArgParser::ParseOrPrintHelp(int argc, char** argv) {
  Parse(argc, argv);
  if (!help_given_) return true;
  std::cout << Usage();
  return false;
}

bool ArgParser::Has(const std::string& name) const {
  if (name == "help") return help_given_;
  return Find(name)->count() > 0;
}

std::string ArgParser::Get(const std::string& name) const {
  auto v = GetOptional(name);
  if (!v) throw UsageError("--" + name + " is required");
  return *v;
}

std::optional<std::string> ArgParser::GetOptional(
    const std::string& name) const {
  const std::vector<std::string> all = GetAll(name);
  if (all.empty()) return std::nullopt;
  return all.back();
}

std::vector<std::string> ArgParser::GetAll(const std::string& name) const {
  if (name == "help") {
    return help_given_ ? std::vector<std::string>{"1"} : std::vector<std::string>{};
  }
  const CLI::Option* opt = Find(name);
  if (opt->get_type_size() == 0) return std::vector<std::string>(opt->count(), "1");  // A flag.
  return opt->results();
}

double ArgParser::GetDouble(const std::string& name,
                            double default_value) const {
  auto v = GetOptional(name);
  if (!v) return default_value;
  auto d = ParseFiniteDouble(*v);
  if (!d) throw UsageError("--" + name + " needs a number, got '" + *v + "'");
  return *d;
}

int ArgParser::GetInt(const std::string& name, int default_value) const {
  auto v = GetOptional(name);
  if (!v) return default_value;
  auto d = ParseInt(*v);
  if (!d) throw UsageError("--" + name + " needs an integer, got '" + *v + "'");
  return static_cast<int>(*d);
}

std::string ArgParser::Usage() const {
  // CLI11 ends the help with a blank line (before its empty footer).
  std::string help = app_->help();
  while (help.size() >= 2 && help[help.size() - 1] == '\n' && help[help.size() - 2] == '\n') {
    help.pop_back();
  }
  return help;
}

int RunTool(const std::string& program, const std::function<int()>& body) {
  // Ceres reports through glog; its warnings (e.g. a rejected LM step that
  // it retries) are not the user's business: errors only, to stderr.
  // glog keeps the name's pointer: it must outlive the process (static
  // storage without a destructor; no heap block for the leak checker).
  static char glog_name[64];
  static const bool glog_started = [&program] {
    FLAGS_logtostderr = true;
    FLAGS_minloglevel = google::GLOG_ERROR;
    std::snprintf(glog_name, sizeof(glog_name), "%s", program.c_str());
    google::InitGoogleLogging(glog_name);
    return true;
  }();
  (void)glog_started;
  try {
    return body();
  } catch (const UsageError& e) {
    std::cerr << program << ": error: " << e.what() << " (see --help)\n";
    return 2;
  } catch (const CheckError& e) {
    std::cerr << program << ": internal error: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << program << ": error: " << e.what() << "\n";
    return 1;
  }
}

void ApplyLogOptions(const std::string& program, const ArgParser& args) {
  SetLogProgram(program);
  if (auto level = args.GetOptional("log-level")) {
    LogLevel parsed;
    if (!ParseLogLevel(*level, &parsed)) {
      throw UsageError("--log-level must be error, warning, info or debug, not '" +
                       *level + "'");
    }
    SetLogLevel(parsed);
  }
}

std::pair<int64_t, int64_t> ParseIndexRange(const std::string& text, const std::string& flag) {
  const size_t colon = text.find(':');
  const std::optional<long long> first =
      colon == std::string::npos ? std::nullopt : ParseInt(text.substr(0, colon));
  const std::optional<long long> last =
      colon == std::string::npos ? std::nullopt : ParseInt(text.substr(colon + 1));
  if (!first || !last || *first < 0 || *last < *first) {
    throw UsageError(flag + " must be FIRST:LAST with 0 <= FIRST <= LAST, not '" + text + "'");
  }
  return {*first, *last};
}

}  // namespace slamdb
