// slamdb_vocab end to end on the images of data/synth_room.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "place/vocabulary.h"
#include "temp_dir_test.h"
#include "test_paths.h"
#include "test_util.h"
#include "util/output_path.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;

class VocabToolTest : public TempDirTest {
 protected:
  VocabToolTest() : TempDirTest("slamdb_vocab_tool_test") {}

  // A folder with the first `n` images of data/synth_room.
  std::string ImageFolder(const std::string& name, int n) {
    const fs::path dir = dir_ / name;
    fs::create_directories(dir);
    std::vector<fs::path> images;
    for (const auto& e : fs::directory_iterator(std::string(SLAMDB_SOURCE_DIR) +
                                                "/data/synth_room/images")) {
      images.push_back(e.path());
    }
    std::sort(images.begin(), images.end());
    for (int i = 0; i < n && i < static_cast<int>(images.size()); ++i) {
      fs::copy_file(images[i], dir / images[i].filename());
    }
    return dir.string();
  }
  CommandResult Vocab(const std::string& args) {
    return RunCommand(std::string(SLAMDB_TOOLS_DIR) + "/slamdb_vocab " + args + " 2>&1");
  }
};

TEST_F(VocabToolTest, TrainsAVocabularyThatLoadsAndIsDeterministic) {
  const std::string images = ImageFolder("images", 6);
  const CommandResult first =
      Vocab("--images " + images + " --out " + Path("a.bin") + " --levels 3 --features 500");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_NE(first.output.find("6 images"), std::string::npos) << first.output;
  const Vocabulary vocabulary = Vocabulary::Load(Path("a.bin"));
  EXPECT_EQ(vocabulary.levels(), 3);
  EXPECT_EQ(vocabulary.branching(), 10);
  EXPECT_GT(vocabulary.NumWords(), 100);
  ASSERT_EQ(Vocab("--images " + images + " --out " + Path("b.bin") +
                  " --levels 3 --features 500").exit_code, 0);
  EXPECT_EQ(ReadFileToString(Path("a.bin")), ReadFileToString(Path("b.bin")));
}

TEST_F(VocabToolTest, InputErrorsNameTheirFileAndLeaveNoOutput) {
  const CommandResult missing =
      Vocab("--images " + Path("nope") + " --out " + Path("v.bin"));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find(Path("nope") + ": not a folder"), std::string::npos)
      << missing.output;

  fs::create_directories(Path("empty"));
  const CommandResult empty =
      Vocab("--images " + Path("empty") + " --out " + Path("v.bin"));
  EXPECT_EQ(empty.exit_code, 1);
  EXPECT_NE(empty.output.find("no image files"), std::string::npos) << empty.output;

  const std::string images = ImageFolder("broken", 2);
  std::ofstream(images + "/zz_corrupt.png") << "not a png";
  const CommandResult corrupt =
      Vocab("--images " + images + " --out " + Path("v.bin"));
  EXPECT_EQ(corrupt.exit_code, 1);
  EXPECT_NE(corrupt.output.find("zz_corrupt.png"), std::string::npos) << corrupt.output;
  EXPECT_EQ(std::count(corrupt.output.begin(), corrupt.output.end(), '\n'), 1)
      << corrupt.output;

  const CommandResult usage = Vocab("--images " + images + " --out " + Path("v.bin") +
                                    " --branching 1");
  EXPECT_EQ(usage.exit_code, 2);
  EXPECT_FALSE(fs::exists(Path("v.bin")));
  EXPECT_FALSE(fs::exists(Path("v.bin.tmp")));
}

}  // namespace
}  // namespace slamdb
