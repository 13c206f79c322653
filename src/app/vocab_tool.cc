#include "app/vocab_tool.h"

#include <algorithm>
#include <filesystem>
#include <iostream>

#include "app/cli.h"
#include "app/synth_tool.h"
#include "features/orb_extractor.h"
#include "io/image.h"
#include "place/vocabulary.h"
#include "util/check.h"
#include "util/output_path.h"
#include "util/timer.h"

namespace slamdb {
namespace {

bool IsImageFile(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".pgm" ||
         ext == ".bmp";
}

// The image files of `dir`, sorted by name. InputError when there are none.
std::vector<std::string> ImagesIn(const std::string& dir) {
  if (!IsDirectory(dir)) throw InputError(dir + ": not a folder");
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.is_regular_file() && IsImageFile(entry.path())) {
      files.push_back(entry.path().string());
    }
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw InputError(dir + ": no image files in the folder");
  return files;
}

struct TrainingSet {
  std::vector<uint8_t> descriptors;
  std::vector<int> image_of;
  int num_images = 0;
};

// ORB features of every image, as the tracker extracts them (an
// undistorted pinhole camera of the image's size).
TrainingSet ExtractTrainingSet(const std::vector<std::string>& files,
                               int num_features) {
  OrbOptions orb;
  orb.num_features = num_features;
  const OrbExtractor extractor(orb);
  TrainingSet set;
  for (const std::string& file : files) {
    ThrowIfInterrupted();
    cv::Mat grey;
    std::string error;
    if (!ReadGreyImage(file, &grey, &error)) throw InputError(file + ": " + error);
    Camera camera;
    camera.width = grey.cols;
    camera.height = grey.rows;
    camera.fx = camera.fy = 1.2 * std::max(grey.cols, grey.rows);
    camera.cx = grey.cols / 2.0;
    camera.cy = grey.rows / 2.0;
    std::vector<Keypoint> keypoints;
    std::vector<uint8_t> descriptors;
    extractor.Extract(grey, camera, &keypoints, &descriptors);
    set.descriptors.insert(set.descriptors.end(), descriptors.begin(), descriptors.end());
    set.image_of.insert(set.image_of.end(), keypoints.size(), set.num_images);
    ++set.num_images;
  }
  return set;
}

}  // namespace

int RunSlamdbVocab(int argc, char** argv) {
  return RunTool("slamdb_vocab", [&]() {
    ArgParser args("slamdb_vocab",
                   "Trains the ORB vocabulary tree of place recognition on every "
                   "image of the folders (k-means++ with the Hamming distance, tf-idf weights); "
                   "tools/train_vocabulary.sh makes the shipped data/orb_vocabulary.bin with it.");
    args.AddOption("images", "a folder of training images; repeat for several");
    args.AddOption("out", "the vocabulary file to write");
    args.AddOption("features", "ORB features per image (2000)");
    args.AddOption("branching", "children per tree node (10)");
    args.AddOption("levels", "tree levels below the root (5)");
    args.AddOption("seed", "k-means seed, a non-negative integer (0)");
    args.Required("images");
    args.Required("out");
    if (!args.ParseOrPrintHelp(argc, argv)) return 0;
    const std::vector<std::string> dirs = args.GetAll("images");
    const std::string out = args.Get("out");
    VocabularyOptions options;
    options.branching = args.GetInt("branching", options.branching);
    options.levels = args.GetInt("levels", options.levels);
    const int seed = args.GetInt("seed", 0);
    const int num_features = args.GetInt("features", 2000);
    if (!options.Check() || seed < 0 || num_features < 10) {
      throw UsageError("--branching 2..64, --levels 1..8, --features >= 10, --seed >= 0");
    }
    options.seed = static_cast<uint32_t>(seed);
    std::vector<std::string> files;
    for (const std::string& dir : dirs) {
      const std::vector<std::string> in_dir = ImagesIn(dir);
      files.insert(files.end(), in_dir.begin(), in_dir.end());
    }
    InstallInterruptHandlers();
    Timer timer;
    const TrainingSet set = ExtractTrainingSet(files, num_features);
    const size_t num_descriptors = set.descriptors.size() / kDescriptorBytes;
    if (num_descriptors == 0) throw InputError("no ORB features in the training images");
    const Vocabulary vocabulary =
        Vocabulary::Train(set.descriptors, set.image_of, set.num_images, options);
    vocabulary.Save(out);
    std::cout << "slamdb_vocab: " << set.num_images << " images, " << num_descriptors
              << " descriptors -> " << vocabulary.NumWords() << " words ("
              << vocabulary.NumNodes() << " nodes, branching " << options.branching
              << ", " << options.levels << " levels) in " << out << " ("
              << timer.ElapsedSeconds() << " s)\n";
    return 0;
  });
}

}  // namespace slamdb
