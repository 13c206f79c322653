// slamdb_compose: a long sequence composed of frame ranges of a real one
// (forward, backward, again...) with the ground truth following every frame
// and a composition.json map of every output frame (see src/synth/compose.h).
//
//   slamdb_compose --in SEQ --out SEQ2 --ranges A:B[,C:D...] [--overwrite]
//
// A:B are inclusive 0-based input frame indices, A > B plays backwards. The
// output folder appears only when complete (also on Ctrl-C). Exit codes as
// RunTool: 1 for input errors (malformed range or one outside the sequence,
// named in the message; unreadable input; no camera; existing SEQ2), 2 for
// usage errors (missing flag).
#pragma once

namespace slamdb {

int RunSlamdbCompose(int argc, char** argv);

}  // namespace slamdb
