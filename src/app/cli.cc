#include "app/cli.h"

#include <glog/logging.h>

#include <cstdio>
#include <iostream>
#include <sstream>

#include "util/check.h"
#include "util/log.h"
#include "util/string_util.h"

namespace slamdb {

ArgParser::ArgParser(std::string program, std::string usage)
    : program_(std::move(program)), usage_(std::move(usage)) {
  AddFlag("help", "print this help");
}

void ArgParser::AddFlag(const std::string& name, const std::string& help) {
  decl_[name] = {false, help};
}

void ArgParser::AddOption(const std::string& name, const std::string& help) {
  decl_[name] = {true, help};
}

void ArgParser::Parse(int argc, char** argv) {
  for (int i = 0; i < argc; ++i) {
    if (i) command_line_ += ' ';
    command_line_ += argv[i];
  }
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (!StartsWith(arg, "--")) {
      throw UsageError("unexpected argument '" + arg + "'");
    }
    std::string name = arg.substr(2);
    std::optional<std::string> value;
    const size_t eq = name.find('=');
    if (eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    auto it = decl_.find(name);
    if (it == decl_.end()) throw UsageError("unknown option --" + name);
    if (it->second.first) {
      if (!value) {
        if (i + 1 >= argc) throw UsageError("--" + name + " needs a value");
        value = argv[++i];
      }
      values_[name].push_back(*value);
    } else {
      if (value) throw UsageError("--" + name + " takes no value");
      values_[name].push_back("1");
    }
  }
}

bool ArgParser::ParseOrPrintHelp(int argc, char** argv) {
  Parse(argc, argv);
  if (!Has("help")) return true;
  std::cout << Usage();
  return false;
}

bool ArgParser::Has(const std::string& name) const {
  THROW_CHECK_MSG(decl_.count(name), "undeclared option " << name);
  return values_.count(name) > 0;
}

std::string ArgParser::Get(const std::string& name) const {
  auto v = GetOptional(name);
  if (!v) throw UsageError("--" + name + " is required");
  return *v;
}

std::optional<std::string> ArgParser::GetOptional(
    const std::string& name) const {
  if (!Has(name)) return std::nullopt;
  return values_.at(name).back();
}

std::vector<std::string> ArgParser::GetAll(const std::string& name) const {
  if (!Has(name)) return {};
  return values_.at(name);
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
  std::ostringstream s;
  s << "usage: " << program_ << " " << usage_ << "\n";
  for (const auto& [name, d] : decl_) {
    s << "  --" << name << (d.first ? " VALUE" : "") << "\t" << d.second
      << "\n";
  }
  return s.str();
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

}  // namespace slamdb
