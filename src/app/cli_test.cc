#include "app/cli.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "util/check.h"

namespace slamdb {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

// argv for ArgParser::Parse from a program name and its arguments.
class Argv {
 public:
  explicit Argv(std::vector<std::string> args) : args_(std::move(args)) {
    args_.insert(args_.begin(), "prog");
    for (std::string& a : args_) ptrs_.push_back(a.data());
    ptrs_.push_back(nullptr);
  }
  int argc() const { return static_cast<int>(args_.size()); }
  char** argv() { return ptrs_.data(); }

 private:
  std::vector<std::string> args_;
  std::vector<char*> ptrs_;
};

// A parser as a tool declares one: options, flags, needs and excludes.
void Declare(ArgParser* args) {
  args->AddOption("db", "database of the run");
  args->AddOption("gt", "ground truth; repeat for several");
  args->AddOption("map", "a map");
  args->AddOption("map-id", "the map of --map");
  args->AddFlag("all-maps", "every map");
  args->AddFlag("overwrite", "replace outputs");
  args->Needs("map-id", "map");
  args->Excludes("map", "all-maps");
}

// The UsageError message of parsing `args`, "" when it parses.
std::string ParseError(std::vector<std::string> args) {
  ArgParser parser("prog", "Does things.");
  Declare(&parser);
  Argv argv(std::move(args));
  try {
    parser.Parse(argv.argc(), argv.argv());
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

TEST(ArgParser, ValuesInBothFormsAndRepeated) {
  ArgParser args("prog", "Does things.");
  Declare(&args);
  Argv argv({"--db", "a.db", "--gt=1.txt", "--gt", "2.txt", "--overwrite", "--map=-3"});
  args.Parse(argv.argc(), argv.argv());
  EXPECT_EQ(args.Get("db"), "a.db");
  EXPECT_THAT(args.GetAll("gt"), ElementsAre("1.txt", "2.txt"));
  EXPECT_EQ(args.Get("gt"), "2.txt");  // The last one.
  EXPECT_EQ(args.GetInt("map", 0), -3);
  EXPECT_TRUE(args.Has("overwrite"));
  EXPECT_FALSE(args.Has("all-maps"));
  EXPECT_FALSE(args.Has("help"));
  EXPECT_FALSE(args.GetOptional("map-id"));
  EXPECT_EQ(args.GetInt("map-id", 7), 7);
  EXPECT_TRUE(args.GetAll("map-id").empty());
  EXPECT_EQ(args.command_line(), "prog --db a.db --gt=1.txt --gt 2.txt --overwrite --map=-3");
  // A value may look like a flag: it is the value.
  ArgParser args2("prog", "");
  Declare(&args2);
  Argv argv2({"--db", "--overwrite"});
  args2.Parse(argv2.argc(), argv2.argv());
  EXPECT_EQ(args2.Get("db"), "--overwrite");
  EXPECT_FALSE(args2.Has("overwrite"));
}

TEST(ArgParser, UsageErrors) {
  EXPECT_EQ(ParseError({"--db", "a.db"}), "");
  EXPECT_THAT(ParseError({"--nope"}), HasSubstr("--nope"));
  EXPECT_THAT(ParseError({"--db", "a.db", "--nope=3"}), HasSubstr("--nope=3"));
  EXPECT_THAT(ParseError({"stray"}), HasSubstr("stray"));
  EXPECT_THAT(ParseError({"--db"}), HasSubstr("--db"));           // Missing value.
  EXPECT_THAT(ParseError({"--db", "a", "b"}), HasSubstr("b"));    // One value each.
  EXPECT_THAT(ParseError({"--overwrite=1"}), HasSubstr("overwrite"));  // A flag takes none.
  EXPECT_THAT(ParseError({"--map-id", "0"}), HasSubstr("--map-id requires --map"));
  EXPECT_EQ(ParseError({"--map-id", "0", "--map", "m.db"}), "");
  EXPECT_THAT(ParseError({"--map", "m.db", "--all-maps"}), HasSubstr("--map excludes --all-maps"));
  EXPECT_THAT(ParseError({"--all-maps", "--map", "m.db"}), HasSubstr("excludes"));
  EXPECT_EQ(ParseError({"--all-maps"}), "");
}

TEST(ArgParser, GetErrors) {
  ArgParser args("prog", "");
  Declare(&args);
  Argv argv({"--map", "x"});
  args.Parse(argv.argc(), argv.argv());
  EXPECT_THROW(args.Get("db"), UsageError);
  EXPECT_THROW(args.GetInt("map", 0), UsageError);
  EXPECT_THROW(args.GetDouble("map", 0), UsageError);
  EXPECT_THROW(args.Has("undeclared"), CheckError);
  EXPECT_THROW(args.AddFlag("db", "again"), CheckError);
  EXPECT_THROW(args.Needs("db", "undeclared"), CheckError);
}

TEST(ArgParser, Required) {
  ArgParser args("prog", "");
  Declare(&args);
  args.Required("db");
  Argv argv({"--map", "x"});
  try {
    args.Parse(argv.argc(), argv.argv());
    FAIL() << "no UsageError";
  } catch (const UsageError& e) {
    EXPECT_THAT(e.what(), HasSubstr("--db is required"));
  }
  EXPECT_THAT(args.Usage(), HasSubstr("--db VALUE REQUIRED"));
}

// Through the tools' funnel: --help is stdout and exit 0 even with other
// errors on the line; a usage error is one line on stderr and exit 2.
TEST(ArgParser, HelpAndUsageErrorThroughRunTool) {
  auto tool = [](std::vector<std::string> a) {
    Argv argv(std::move(a));
    return RunTool("prog", [&]() {
      ArgParser args("prog", "Does things to a database, at length: this sentence is long "
                             "enough to be wrapped at the help text's width of one hundred "
                             "columns.");
      Declare(&args);
      args.Required("db");
      if (!args.ParseOrPrintHelp(argv.argc(), argv.argv())) return 0;
      return 5;
    });
  };
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  EXPECT_EQ(tool({"--help", "--nope", "--map-id", "1"}), 0);
  const std::string help = testing::internal::GetCapturedStdout();
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_THAT(help, HasSubstr("Does things to a database"));
  EXPECT_THAT(help, HasSubstr("Usage: prog [OPTIONS]"));
  EXPECT_THAT(help, HasSubstr("--gt VALUE"));
  EXPECT_THAT(help, HasSubstr("ground truth; repeat for several"));
  EXPECT_THAT(help, HasSubstr("the map of --map. Needs --map."));
  EXPECT_THAT(help, HasSubstr("a map. Excludes --all-maps."));
  EXPECT_THAT(help, HasSubstr("every map. Excludes --map."));
  EXPECT_THAT(help, ::testing::EndsWith("replace outputs\n"));  // No blank line after.
  for (size_t begin = 0, end; begin < help.size(); begin = end + 1) {
    end = help.find('\n', begin);
    EXPECT_LE(end - begin, 100u) << help.substr(begin, end - begin);
  }
  testing::internal::CaptureStdout();
  EXPECT_EQ(tool({"-h"}), 0);
  EXPECT_EQ(testing::internal::GetCapturedStdout(), help);

  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  EXPECT_EQ(tool({"--db", "a", "--nope"}), 2);
  EXPECT_EQ(tool({"--map-id", "1", "--map", "m", "--db"}), 2);
  EXPECT_EQ(tool({"--db", "a"}), 5);
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 2) << err;
  EXPECT_THAT(err, HasSubstr("prog: error: "));
  EXPECT_THAT(err, HasSubstr("--nope"));
  EXPECT_THAT(err, HasSubstr("(see --help)"));
}

}  // namespace
}  // namespace slamdb
