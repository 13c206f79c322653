// slamdb_perturb: a perturbed copy of a sequence (standby, pure rotation,
// blur, dark, noise, occlusion, moving object) with exact ground truth and a
// perturbations.json map of every output frame (see src/synth/perturb.h).
//
//   slamdb_perturb --in SEQ --out SEQ2 --spec KIND:FIRST:COUNT[:PARAM]
//                  [--spec ...] [--frames N] [--seed S=0] [--overwrite]
//
// --frames keeps only the first N input frames. The output folder appears
// only when complete. Exit codes as RunTool: 1 for input errors (bad spec,
// named in the message; unreadable input; existing SEQ2), 2 for usage errors.
#pragma once

namespace slamdb {

int RunSlamdbPerturb(int argc, char** argv);

}  // namespace slamdb
