// slamdb_db_bench: what storing every frame costs the SLAM thread. For each
// feature count, extracts ORB from the first frames of a real dataset, builds
// a realistic FrameRecord per frame (keypoints, descriptors, ~300 matches to
// the previous frame, ~300 point matches, a pose) and writes it through the
// threaded DatabaseWriter into a temporary database, while extracting the
// next frames. The same records are then written synchronously (one
// transaction per frame, no writer thread) as the baseline.
//
//   slamdb_db_bench --dataset DIR [--frames N] [--features 1000,2000]
//                   [--db-dir DIR]
//
// Prints one table row per feature count: keypoints/frame, extraction
// ms/frame, enqueue ms/frame on the producer (what the SLAM thread pays: wall
// mean and max, and the producer thread's CPU time, which excludes waiting for
// a core on a loaded machine), writer-thread ms/frame (apply + commit,
// amortized), commits, database bytes/frame, and the synchronous baseline's
// ms/frame and bytes/frame. The temporary databases (in --db-dir, default the
// system temp folder) are removed afterwards. Exit codes as RunTool.
#pragma once

namespace slamdb {

int RunSlamdbDbBench(int argc, char** argv);

}  // namespace slamdb
