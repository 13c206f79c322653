// One SLAM run of a dataset into a new database: what slamdb_run does
// between checking its inputs and summarizing, shared with slamdb_bench.
//
//   PrepareRun   checks that the camera fits the dataset's images and fills
//                the settings that depend on the dataset (keyframe_max_frames
//                0 becomes the frame rate);
//   RunSequence  creates the database, writes the run and camera rows, feeds
//                every frame to a SlamSystem (at its timestamp when
//                realtime), finishes it and returns where the time went.
//
// Thread safety: RunSequence runs the pipeline's threads itself and may be
// called from any one thread at a time per database path.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

#include "app/config.h"
#include "app/slam_system.h"
#include "db/database.h"
#include "geometry/camera.h"
#include "io/dataset.h"

namespace slamdb {

// Frames per second from the median timestamp step (30 for a dataset of one
// frame or with non-increasing timestamps).
double DatasetFrameRate(const Dataset& dataset);

// GuessedCamera for the size of the dataset's first frame; InputError naming
// it when it cannot be read.
Camera GuessCameraFromFirstFrame(const Dataset& dataset);

// Throws InputError naming the first image and `camera_source` when the first
// image's size is not the camera's; fills config->tracking.keyframes.max_frames
// when it is 0.
void PrepareRun(const Dataset& dataset, const Camera& camera,
                const std::string& camera_source, SlamdbConfig* config);

struct RunProgress {
  size_t frames_done = 0;
  size_t frames_total = 0;
  double elapsed_s = 0;
  FrameCounts counts;
};

struct SequenceRunOptions {
  SlamSystemOptions system;
  // Feed each frame no earlier than its timestamp (ORB-SLAM3's examples).
  bool realtime = false;
  // Process only the first max_frames frames; 0: all.
  size_t max_frames = 0;
  // Continue the unfinished run in the database at db_path (kept, written
  // on) from its first missing frame, in the map of its last tracked frame
  // (relocalizing there); `run` is then not written.
  bool resume = false;
  // Localize in map base_map_id of the database at base_map (slamdb_run
  // --map; checked by CheckBaseMap): the new database starts as a copy of
  // it, `run` goes after its runs with frame ids after its frames', and the
  // tracker starts lost in that map, so the first frame relocalizes.
  std::string base_map;
  map_t base_map_id = kInvalidMapId;
  // After the run, print what each database statement did (executions,
  // rows, bytes bound, step time; totals and per frame) and the pages
  // written, most time first (slamdb_run --db-profile).
  bool print_db_profile = false;
  // Called in the caller's thread after each frame (progress display).
  std::function<void(const RunProgress&)> on_frame;
};

// The map of `base` that `slamdb_run --map` localizes in: `map_id`, or when
// kInvalidMapId the one with the most keyframes. Throws InputError naming
// the file when the run there has not finished, has no such map or a map
// without keyframes, when its camera is not `camera` (from
// `camera_source`) or its feature pyramid is not the one of `config`.
map_t CheckBaseMap(const Database& base, map_t map_id, const Camera& camera,
                   const std::string& camera_source, const SlamdbConfig& config);

// Runs `dataset` into a new database at `db_path` (which must not exist), or
// on into it when options.resume.
// Returns the run's stage times (StageTimes::db_write_ms included).
StageTimes RunSequence(const Dataset& dataset, const Camera& camera,
                       const SlamdbConfig& config, const RunInfo& run,
                       const std::string& db_path,
                       const SequenceRunOptions& options);

}  // namespace slamdb
