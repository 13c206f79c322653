#include "app/perturb_tool.h"

#include <iostream>
#include <optional>

#include "app/cli.h"
#include "util/check.h"
#include "app/synth_tool.h"
#include "io/camera_file.h"
#include "synth/perturb.h"
#include "synth/recamera.h"
#include "util/string_util.h"
#include "util/timer.h"

namespace slamdb {

int RunSlamdbPerturb(int argc, char** argv) {
  return RunTool("slamdb_perturb", [&]() {
    ArgParser args("slamdb_perturb",
                   "Makes the recovery worker's failure cases out of a real sequence: inserts or "
                   "modifies frames as each --spec says and writes perturbations.json. With "
                   "--recamera, re-renders the sequence through another camera instead.");
    args.AddOption("in",
                   "input sequence folder (rgb.txt, camera.yaml, groundtruth.txt), or a "
                   "video file with STEM.yaml or camera.yaml beside it (its frames are "
                   "written out as PNG)");
    args.AddOption("out", "output sequence folder (must not exist)");
    args.AddOption("spec",
                   "a perturbation KIND:FIRST:COUNT[:PARAM]; repeat for several "
                   "(non-overlapping). standby[:JITTER_PX=0.3] and rotation[:DEG=15] insert "
                   "COUNT frames before FIRST; blur[:SIGMA_PX=6], dark[:GAIN=0.15], "
                   "noise[:SIGMA=25], occlusion[:FRACTION=0.8] and object[:SIZE=0.35] modify "
                   "frames FIRST..FIRST+COUNT-1");
    args.AddOption("frames", "keep only the first N input frames (all)");
    args.AddOption("seed", "random seed, a non-negative integer (0)");
    args.AddOption("recamera",
                   "camera file: the sequence seen through this camera (e.g. a fisheye, "
                   "model: kannala_brandt) from the same centres and orientations, each pixel "
                   "sampled exactly through both models; the ground truth is copied");
    args.AddFlag("overwrite", "replace an existing output folder");
    args.Required("in");
    args.Required("out");
    args.Excludes("recamera", "spec");
    args.Excludes("recamera", "seed");
    if (!args.ParseOrPrintHelp(argc, argv)) return 0;
    if (!args.Has("spec") && !args.Has("recamera")) {
      throw UsageError("--spec or --recamera is required");
    }
    PerturbOptions options;
    options.input_dir = args.Get("in");
    options.output_dir = args.Get("out");
    options.specs = args.GetAll("spec");
    options.max_frames = args.GetInt("frames", 0);
    if (args.Has("frames") && options.max_frames < 1) {
      throw UsageError("--frames needs a positive integer");
    }
    if (const auto seed = args.GetOptional("seed")) {
      const std::optional<long long> v = ParseInt(*seed);
      if (!v || *v < 0) {
        throw UsageError("--seed needs a non-negative integer, got '" + *seed +
                         "'");
      }
      options.seed = static_cast<uint64_t>(*v);
    }
    options.overwrite = args.Has("overwrite");
    options.command_line = args.command_line();
    InstallInterruptHandlers();
    Timer timer;
    if (const auto camera_file = args.GetOptional("recamera")) {
      RecameraOptions r;
      r.input_dir = options.input_dir;
      r.output_dir = options.output_dir;
      r.camera = LoadCameraFile(*camera_file).camera;
      if (!r.camera.Validate().empty()) {
        throw InputError(*camera_file + ": the camera needs its image size");
      }
      r.max_frames = options.max_frames;
      r.overwrite = options.overwrite;
      r.command_line = options.command_line;
      const RecameraResult result =
          RecameraSequence(r, [](int, int) { ThrowIfInterrupted(); });
      std::cout << "slamdb_perturb: " << result.frames << " frames seen through "
                << r.camera.ModelName() << " in " << options.output_dir << " ("
                << result.mean_valid_fraction * 100 << "% of the pixels seen by the input; "
                << timer.ElapsedSeconds() << " s)\n";
      return 0;
    }
    const PerturbResult result =
        PerturbSequence(options, [](int, int) { ThrowIfInterrupted(); });
    std::cout << "slamdb_perturb: " << result.input_frames
              << " input frames -> " << result.output_frames << " frames ("
              << result.degraded_frames << " degraded or synthesized) in "
              << options.output_dir << " (" << timer.ElapsedSeconds()
              << " s)\n";
    return 0;
  });
}

}  // namespace slamdb
