// slamdb_recover: re-runs the recovery worker on a finished run from its
// stored rows (no image decoding, no feature extraction), so recovery can be
// tuned without rerunning the SLAM.
//
//   slamdb_recover --db IN.db --out OUT.db [--config FILE] [--gt FILE]
//                  [--summary-json FILE] [--overwrite]
//
// OUT.db is a copy of IN.db in which, for every init, reinit and
// relocalization event, the lost (and unrecoverable) frames before it are
// registered against the map as the run left it (rebuilt from the rows),
// between recovery_start and recovery_end events. The pyramid comes from the
// run's stored configuration; --config overrides the recovery keys.
// Recovered frames are not made keyframes here (that needs local mapping,
// which this tool does not run). Prints the completeness before and after.
#pragma once

namespace slamdb {

int RunSlamdbRecover(int argc, char** argv);

}  // namespace slamdb
