// slamdb_compose: a long sequence made of frame ranges of a real one, e.g.
// a sequence played forward, backward and forward again, so that it revisits
// places (loop closing, map merging), with the ground truth following every
// frame.
//
// Ranges are "A:B" with A and B inclusive input frame indices (0-based);
// A > B plays frames A, A-1, ..., B. Ranges are concatenated in order, and
// output frame k shows at t0 + k * period (t0 the first input timestamp,
// period the input's frame period, see FramePeriod), whatever its source.
#pragma once

#include <string>
#include <vector>

#include "synth/progress.h"

namespace slamdb {

// One range of input frames, first..last inclusive in playing order.
struct ComposeRange {
  int first = 0;
  int last = 0;
  std::string text;  // As given, for messages.

  bool backward() const { return first > last; }
  int size() const { return (backward() ? first - last : last - first) + 1; }
};

// Parses "A:B[,C:D...]" (fields may have surrounding spaces). Throws
// InputError "range 'TEXT': PROBLEM" naming the bad range (not A:B, A or B
// not a non-negative integer), or naming the list when it is empty or has
// an empty entry.
std::vector<ComposeRange> ParseComposeRanges(const std::string& text);

// Checks the ranges against a sequence of `num_frames` input frames: throws
// InputError "range 'A:B': frame F is outside the sequence (N frames,
// 0..N-1)" for the first range with an index >= num_frames.
void ValidateComposeRanges(const std::vector<ComposeRange>& ranges,
                           int num_frames);

// One output frame of the plan.
struct ComposedFrame {
  int source_index = 0;  // Input frame it shows.
  int range = 0;         // Index into the ranges.
  double timestamp = 0;  // Output timestamp (microsecond-rounded).
};

// Output frames in order: every range's frames in its playing order, frame
// k at t0 + k * period rounded to the microsecond (rgb.txt precision).
// Requires period > 0.
std::vector<ComposedFrame> PlanComposition(
    const std::vector<ComposeRange>& ranges, double t0, double period);

struct ComposeOptions {
  std::string input_dir;
  std::string output_dir;
  std::string ranges;  // "A:B[,C:D...]", see ParseComposeRanges.
  bool overwrite = false;
  std::string command_line;  // Recorded in README.txt.

  bool Check() const { return !input_dir.empty() && !output_dir.empty(); }
};

struct ComposeResult {
  int input_frames = 0;
  int output_frames = 0;
  int ranges = 0;
  int groundtruth_rows = 0;  // Output frames with a ground-truth row.
  int linked_images = 0;     // Images hard-linked to the input's file.
  int copied_images = 0;     // Images copied (no hard link possible).
  int decoded_frames = 0;    // Video frames decoded and written as PNG.
};

// Reads the input (OpenDataset; a camera calibration is required, ground
// truth optional) and writes the composed sequence into output_dir
// atomically (ScopedOutput): rgb.txt, images/NNNNNN.EXT (each the source
// frame's file byte for byte: a hard link when the file system allows, else
// a copy), camera.yaml, groundtruth.txt when the input has one (the source
// frame's row, found within GroundTruthTolerance, at the output timestamp;
// frames without a row get none), composition.json (the source of every
// output frame) and README.txt. Throws InputError for bad ranges (naming
// the range), unreadable inputs (naming the file) or an existing output
// without `overwrite`; nothing is left behind then. Requires
// options.Check(). `progress` is called after each frame and may throw.
ComposeResult ComposeSequence(const ComposeOptions& options,
                              const ProgressCallback& progress = {});

}  // namespace slamdb
