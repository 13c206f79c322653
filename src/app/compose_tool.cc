#include "app/compose_tool.h"

#include <iostream>

#include "app/cli.h"
#include "app/synth_tool.h"
#include "synth/compose.h"
#include "util/timer.h"

namespace slamdb {

int RunSlamdbCompose(int argc, char** argv) {
  return RunTool("slamdb_compose", [&]() {
    ArgParser args("slamdb_compose",
                   "Composes a long sequence that revisits places (loop closing, "
                   "map merging) from ranges of a real one. Output frame k is at t0 + k * period "
                   "(the input's first stamp and frame period) and is the source frame's file "
                   "byte for byte (a hard link where possible), with the source frame's "
                   "ground-truth row. Writes composition.json (the source of every output frame) "
                   "and README.txt.");
    args.AddOption("in",
                   "input sequence folder (rgb.txt, camera.yaml, groundtruth.txt), or a "
                   "video file with STEM.yaml or camera.yaml beside it (its frames are "
                   "written out as PNG)");
    args.AddOption("out", "output sequence folder (must not exist)");
    args.AddOption("ranges", "comma-separated frame ranges A:B, in order: A:B are inclusive "
                   "0-based input frame indices, A > B plays them backwards; e.g. --ranges "
                   "0:389,388:0,1:389");
    args.AddFlag("overwrite", "replace an existing output folder");
    args.Required("in");
    args.Required("out");
    args.Required("ranges");
    if (!args.ParseOrPrintHelp(argc, argv)) return 0;
    ComposeOptions options;
    options.input_dir = args.Get("in");
    options.output_dir = args.Get("out");
    options.ranges = args.Get("ranges");
    if (options.input_dir.empty() || options.output_dir.empty()) {
      throw UsageError("--in and --out need a folder");
    }
    options.overwrite = args.Has("overwrite");
    options.command_line = args.command_line();
    InstallInterruptHandlers();
    Timer timer;
    const ComposeResult result =
        ComposeSequence(options, [](int, int) { ThrowIfInterrupted(); });
    std::cout << "slamdb_compose: " << result.output_frames
              << " output frames from " << result.input_frames
              << " input frames (" << result.ranges << " ranges) in "
              << options.output_dir << " (" << timer.ElapsedSeconds()
              << " s)\n";
    return 0;
  });
}

}  // namespace slamdb
