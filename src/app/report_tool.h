// slamdb_report: one self-contained HTML page of one or more runs (issue 6).
//
//   slamdb_report --db RUN.db [--db RUN2.db ...] [--gt GT.txt [--gt GT2.txt ...]]
//                 --out REPORT.html [--title TEXT] [--overwrite]
//
// The page (report/html_report.h): the summary table with one column per
// database (the recovery paper's Table 2: online and overall TCR, RMS ATE,
// RMS RPE, maps, keyframes, map points, mean track and recover time), the
// status of every frame of every run on one axis, and per run the top and
// side view of the trajectory against the ground truth, the per-frame
// timeline, the loss stretches, the maps and the events. Give two databases
// (e.g. with and without recovery) for the side-by-side comparison.
//
// The accuracy and completeness figures are computed by the code slamdb_eval
// uses (app/estimate_io.h: ReadGroundTruth, EstimateFromFrameRows, then
// EvaluateTrajectory with slamdb_eval's default options), so they equal
// `slamdb_eval --gt GT.txt --db RUN.db --json`; maps, keyframes, map points
// and mean track time are slamdb_run's summary's (app/run_summary.h:
// SummarizeRun), the mean recover time averages the frames' recover_ms (the
// frames the recovery worker processed). One --gt applies to every
// database; otherwise give one per --db, in the same order.
//
// Every input is read and checked before the output is created. The page is
// written to a temporary sibling and renamed to REPORT.html when complete;
// an existing REPORT.html is refused unless --overwrite. Exit codes as
// RunTool: 1 for input errors (missing database, not a slamdb database, bad
// ground truth, unwritable or existing output; one line naming the file), 2
// for usage errors.
#pragma once

namespace slamdb {

int RunSlamdbReport(int argc, char** argv);

}  // namespace slamdb
