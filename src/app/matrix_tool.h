// slamdb_matrix: the robustness matrix of issue 20 in one command. Every
// kind of slamdb_perturb (and combinations of them) at three strengths, on
// several sequences and seeds, with and without recovery, optionally against
// another build's slamdb_run; one markdown table and one JSON file.
//
//   slamdb_matrix --data DIR [--sequences A,B] [--kinds LIST] [--strengths 1,2,3]
//                 [--seeds 0,1,2] [--recovery on,off] [--config FILE] [--bin DIR]
//                 [--baseline-bin DIR] [--jobs N] [--work DIR] [--note TEXT]
//                 [--markdown FILE] [--json FILE]
//
// A perturbed sequence is made once per sequence, kind, strength and seed by
// BIN/slamdb_perturb (into WORK/sequences, reused when its
// perturbations.json holds the same specs and seed) and run by
// BIN/slamdb_run --sequential (and BASELINE/slamdb_run) into WORK/runs.
// The cell list, specs, aggregation and table are app/robustness_matrix.h.
#pragma once

namespace slamdb {

int RunSlamdbMatrix(int argc, char** argv);

}  // namespace slamdb
