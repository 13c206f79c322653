#include "app/perturb_tool.h"

#include <iostream>
#include <optional>

#include "app/cli.h"
#include "app/synth_tool.h"
#include "synth/perturb.h"
#include "util/string_util.h"
#include "util/timer.h"

namespace slamdb {

int RunSlamdbPerturb(int argc, char** argv) {
  return RunTool("slamdb_perturb", [&]() {
    ArgParser args("slamdb_perturb",
                   "Makes the recovery worker's failure cases out of a real sequence: inserts or "
                   "modifies frames as each --spec says and writes perturbations.json.");
    args.AddOption("in",
                   "input sequence folder (rgb.txt, camera.yaml, "
                   "groundtruth.txt)");
    args.AddOption("out", "output sequence folder (must not exist)");
    args.AddOption("spec",
                   "a perturbation KIND:FIRST:COUNT[:PARAM]; repeat for several "
                   "(non-overlapping). standby[:JITTER_PX=0.3] and rotation[:DEG=15] insert "
                   "COUNT frames before FIRST; blur[:SIGMA_PX=6], dark[:GAIN=0.15], "
                   "noise[:SIGMA=25], occlusion[:FRACTION=0.8] and object[:SIZE=0.35] modify "
                   "frames FIRST..FIRST+COUNT-1");
    args.AddOption("frames", "keep only the first N input frames (all)");
    args.AddOption("seed", "random seed, a non-negative integer (0)");
    args.AddFlag("overwrite", "replace an existing output folder");
    args.Required("in");
    args.Required("out");
    args.Required("spec");
    if (!args.ParseOrPrintHelp(argc, argv)) return 0;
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
