// slamdb_bench: sequences run with and without recovery in one invocation,
// one comparison table, and where the time goes (the recovery paper's
// Table 1: per-stage time per frame, mapping per keyframe, recovery per
// recovered frame) with the first and last tenth of each run's frames.
//
//   slamdb_bench --data DIR --work DIR [--sequences A,B,...]
//                [--perturb SEQ:KIND:FIRST:COUNT[:PARAM]]...
//                [--mode sequential|threaded|realtime] [--config FILE]
//                [--json FILE] [--max-frames N]
//
// --data holds sequences in the ../shared/data layout (rgb.txt, images,
// camera.yaml, groundtruth.txt); all of them unless --sequences names some.
// Each --perturb adds a variant SEQ+KIND made by slamdb_perturb's code into
// WORK/sequences (kept and reused while its perturbations.json holds the same
// spec). Databases go to WORK/NAME.recovery.db and WORK/NAME.no_recovery.db
// (replaced). Sequential mode (the default) gives both runs the same frames
// and deterministic TCR/ATE; realtime feeds frames at their timestamps.
#pragma once

namespace slamdb {

int RunSlamdbBench(int argc, char** argv);

}  // namespace slamdb
