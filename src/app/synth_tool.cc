#include "app/synth_tool.h"

#include <csignal>
#include <iostream>
#include <optional>

#include "app/cli.h"
#include "synth/synth_sequence.h"
#include "util/check.h"
#include "util/string_util.h"
#include "util/timer.h"

namespace slamdb {

namespace {
volatile std::sig_atomic_t g_interrupted = 0;
void OnSignal(int) { g_interrupted = 1; }
}  // namespace

void InstallInterruptHandlers() {
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
}

void ThrowIfInterrupted() {
  if (g_interrupted) throw InputError("interrupted; no output written");
}

int RunSlamdbSynth(int argc, char** argv) {
  return RunTool("slamdb_synth", [&]() {
    ArgParser args("slamdb_synth",
                   "Renders a textured 3-D room with exact ground truth, in the "
                   "../shared/data layout. The camera sweeps back and forth over the same views "
                   "(period 12 s), or with --loop circles the room's centre looking outward: a "
                   "loop to close.");
    args.AddOption("out", "output sequence folder (must not exist)");
    args.AddOption("frames", "number of frames (300)");
    args.AddOption("width", "image width in pixels (640)");
    args.AddOption("height", "image height in pixels (480)");
    args.AddOption("fps", "frame rate (30)");
    args.AddOption("seed", "texture seed, a non-negative integer (0)");
    args.AddFlag("distortion", "render through radtan lens distortion");
    args.AddFlag("loop", "the camera circles the room looking outward (a loop to close)");
    args.AddOption("loop-period", "seconds per lap of --loop (25)");
    args.AddFlag("overwrite", "replace an existing output folder");
    args.Required("out");
    args.Needs("loop-period", "loop");
    if (!args.ParseOrPrintHelp(argc, argv)) return 0;
    SynthSequenceOptions options;
    options.frames = args.GetInt("frames", options.frames);
    options.width = args.GetInt("width", options.width);
    options.height = args.GetInt("height", options.height);
    options.fps = args.GetDouble("fps", options.fps);
    options.distortion = args.Has("distortion");
    options.loop = args.Has("loop");
    options.loop_period_s = args.GetDouble("loop-period", options.loop_period_s);
    if (const auto seed = args.GetOptional("seed")) {
      const std::optional<long long> v = ParseInt(*seed);
      if (!v || *v < 0) {
        throw UsageError("--seed needs a non-negative integer, got '" + *seed +
                         "'");
      }
      options.seed = static_cast<uint64_t>(*v);
    }
    if (!options.Check()) throw UsageError(options.Problem());
    const std::string out = args.Get("out");
    InstallInterruptHandlers();
    Timer timer;
    WriteSynthSequence(options, out, args.Has("overwrite"), args.command_line(),
                       [](int, int) { ThrowIfInterrupted(); });
    std::cout << "slamdb_synth: wrote " << options.frames << " frames to "
              << out << " in " << timer.ElapsedSeconds() << " s\n";
    return 0;
  });
}

}  // namespace slamdb
