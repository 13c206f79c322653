#include "synth/recamera.h"

#include <cstdio>
#include <filesystem>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "io/video.h"
#include "io/camera_file.h"
#include "io/dataset.h"
#include "io/image.h"
#include "synth/warp.h"
#include "util/check.h"
#include "util/output_path.h"

namespace slamdb {

RecameraResult RecameraSequence(const RecameraOptions& options, const ProgressCallback& progress) {
  THROW_CHECK_MSG(options.camera.Validate().empty(), options.camera.Validate());
  THROW_CHECK_GE(options.max_frames, 0);
  const Dataset dataset = OpenDataset(options.input_dir);
  if (!dataset.camera) throw InputError(options.input_dir + ": no camera file");
  const Camera& source = dataset.camera->camera;
  const std::string problem = source.Validate();
  if (!problem.empty()) throw InputError(dataset.camera_path + ": " + problem);
  int n = static_cast<int>(dataset.frames.size());
  if (options.max_frames > 0) n = std::min(n, options.max_frames);

  ScopedOutput out(options.output_dir, ScopedOutput::Kind::kDirectory, options.overwrite);
  const std::string dir = out.temp_path();
  std::filesystem::create_directories(dir + "/images");
  const RotationWarper warper(source, options.camera);
  RecameraResult result;
  std::ostringstream rgb;
  rgb << "# " << options.input_dir << " seen through " << options.camera.ModelName()
      << " (slamdb_perturb --recamera): timestamp filename\n";
  char name[32];
  double valid_sum = 0;
  FrameReader reader;  // Image files and video frames ("FILE#N").
  for (int i = 0; i < n; ++i) {
    const std::string path = dataset.ImagePath(i);
    cv::Mat grey;
    std::string error;
    if (!reader.Read(path, &grey, &error)) throw InputError(path + ": " + error);
    if (grey.cols != source.width || grey.rows != source.height) {
      throw InputError(path + ": image is " + std::to_string(grey.cols) + "x" +
                       std::to_string(grey.rows) + ", the camera " + dataset.camera_path);
    }
    double valid = 0;
    const cv::Mat image = warper.Warp(grey, Eigen::Quaterniond::Identity(), false, &valid);
    valid_sum += valid;
    std::snprintf(name, sizeof(name), "images/%06d.png", i);
    if (!cv::imwrite(JoinPath(dir, name), image)) throw InputError(JoinPath(dir, name) + ": cannot write");
    char stamp[64];
    std::snprintf(stamp, sizeof(stamp), "%.6f", dataset.frames[i].timestamp);
    rgb << stamp << " " << name << "\n";
    if (progress) progress(i + 1, n);
  }
  WriteFileAtomically(JoinPath(dir, "rgb.txt"), rgb.str());
  WriteCameraYaml(JoinPath(dir, "camera.yaml"), options.camera, dataset.camera->fps,
                  "Written by slamdb_perturb --recamera.");
  if (!dataset.groundtruth_path.empty()) {
    std::filesystem::copy_file(dataset.groundtruth_path, JoinPath(dir, "groundtruth.txt"));
  }
  result.frames = n;
  result.mean_valid_fraction = n > 0 ? valid_sum / n : 0;
  std::ostringstream readme;
  readme << options.input_dir << " (" << n << " frames) seen through the camera in camera.yaml ("
         << options.camera.ModelName() << "), from the same centres and orientations: the ground "
         << "truth is the input's. " << result.mean_valid_fraction * 100
         << "% of the output pixels have a source pixel; the others are black.\n"
         << "Command: " << options.command_line << "\n";
  WriteFileAtomically(JoinPath(dir, "README.txt"), readme.str());
  out.Commit();
  return result;
}

}  // namespace slamdb
