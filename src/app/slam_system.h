// The SLAM pipeline wired together: image reading and ORB extraction, the
// tracker, the map owner (local mapping), and the database writer. Every
// input frame produces one ledger row whatever happened.
//
// Threads: in threaded mode local mapping runs in its own thread fed by a
// bounded queue of proposals, the recovery worker in its own thread fed by
// a queue of triggers (it reads committed rows through its own read-only
// connection), and the database writer runs in its own thread; the
// caller's thread extracts and tracks (the caller decodes the images:
// RunSequence does it ahead, in a thread of its own). Sequential mode
// runs every stage in the caller's thread, in order, deterministically.
//
// Thread safety: ProcessFrame() and Finish() from one thread.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "app/config.h"
#include "db/database.h"
#include "geometry/camera.h"
#include "io/image_prefetch.h"
#include "scene/map.h"

namespace slamdb {

struct SlamSystemOptions {
  bool sequential = false;
  // Run the recovery worker after every (re)initialization and
  // relocalization (its own thread unless sequential).
  bool recovery = true;
  // Threaded mode: how many recovered keyframes the worker may hand to
  // local mapping per live frame tracked (it waits for the next frame when
  // it has used them up; recovered non-keyframes are not limited). They are
  // mapped between live frames: the tracker waits for the one in flight
  // before it tracks, so it never finds local mapping busy with recovery; 0: no
  // limit and the tracker waits until the worker is done with its backlog
  // before it tracks the next live frame (the paper's "unlimited").
  // Sequential mode always runs recovery to the end before the next frame.
  int recovery_keyframes_per_frame = 1;
  // Threaded mode: after a keyframe, the next frame waits until local
  // mapping has added the keyframe's new points to the map (published before
  // its local bundle adjustment, which goes on meanwhile). For input no
  // clock paces (slamdb_run without --realtime): without it the tracker
  // outruns local mapping, tracks against maps that lack the last
  // keyframes' points and loses frames in a fast turn. Live input (false)
  // keeps ORB-SLAM's behaviour: frames do not wait.
  bool wait_for_mapping = false;
};

// Where the time went, summed over the frames so far (wall ms). track_ms
// is what the ledger's track_ms sums to: extraction plus the tracker's
// stages (and the bookkeeping between them); image decoding is not part of it (as
// in ORB-SLAM3's examples, which time TrackMonocular on a decoded image).
struct StageTimes {
  int64_t frames = 0;
  double read_ms = 0;  // Image decoding (not in track_ms; threaded: ahead, in its own thread).
  double extract_ms = 0;
  double initialize_ms = 0;
  double frame_ms = 0;
  double local_map_ms = 0;
  double search_ms = 0;
  double pose_ms = 0;
  double relocalize_ms = 0;
  double keyframe_ms = 0;
  double track_ms = 0;
  // Local mapping (its own thread unless sequential): proposals processed
  // and the time spent on them.
  int64_t mapping_jobs = 0;
  double mapping_ms = 0;
  // Keyframe proposals among them and their stages (ms, summed).
  int64_t mapping_keyframes = 0;
  double insert_ms = 0, point_culling_ms = 0, creation_ms = 0, fusion_ms = 0,
         local_ba_ms = 0, keyframe_culling_ms = 0, snapshot_ms = 0;
  // Size of the local bundle adjustments that ran (summed).
  int64_t local_bas = 0, ba_free_keyframes = 0, ba_fixed_keyframes = 0,
          ba_points = 0, ba_observations = 0;
  // Local bundle adjustments stopped early for a tracker that needed a
  // keyframe (threaded mode only).
  int64_t local_bas_stopped = 0;
  // Loops detected by local mapping (events of type loop), those corrected
  // (mapping.correct_loops), and the time of loop detection and correction
  // (ms, summed over keyframes).
  int64_t loops_detected = 0, loops_corrected = 0;
  int64_t merges = 0;  // Maps merged into another.
  int64_t global_bas = 0;  // After loops and merges (LocalMapperOptions).
  double global_ba_ms = 0;
  double loop_detection_ms = 0;
  // SlamSystemOptions::wait_for_mapping: time the tracker waited for a
  // keyframe's points between frames (not in track_ms), and how many times.
  double mapping_wait_ms = 0;
  int64_t mapping_waits = 0;
  // Recovery: runs, frames tried and recovered, time per frame (sum, max).
  int64_t recovery_runs = 0, recovery_frames = 0, recovered_frames = 0;
  double recover_ms = 0, max_recover_ms = 0;
  // Recovered frames made keyframes, and the local mapping time the worker
  // waited for them; recovered non-keyframes and their time. The max of a
  // keyframe is its registration and its local mapping together.
  int64_t recovery_keyframes = 0, recovered_non_keyframes = 0;
  double recovery_keyframe_ms = 0, recover_keyframe_ms = 0,
         max_recover_keyframe_ms = 0, recover_non_keyframe_ms = 0,
         max_recover_non_keyframe_ms = 0;
  // The database writer thread's time applying jobs and committing (wall),
  // and its CPU time in it.
  double db_write_ms = 0;
  double db_write_cpu_ms = 0;
  // Threaded: the writer's WAL checkpoints on their own thread (not in
  // db_write_ms).
  int64_t db_checkpoints = 0;
  double db_checkpoint_ms = 0;
};

// Frames processed so far by status, and the map the tracker is in
// (kInvalidMapId before the first map). Recovered frames were lost first.
struct FrameCounts {
  int64_t frames = 0;
  int64_t tracked = 0;
  int64_t recovered = 0;
  int64_t lost = 0;  // Untracked and not (yet) recovered.
  map_t map_id = kInvalidMapId;
};

class SlamSystem {
 public:
  // `db` must be an empty, freshly created database that outlives the
  // system; the run and camera rows are written by the caller.
  SlamSystem(const SlamdbConfig& config, const Camera& camera,
             camera_t camera_id, const SlamSystemOptions& options,
             Database* db);
  ~SlamSystem();

  // A resumed run, before the first frame: `map` (rebuilt from the
  // database) becomes the active map with the tracker lost in it, so the
  // first frame relocalizes; `other_maps` (the run's other maps left at the
  // kill) join the atlas beside it, for relocalization and merges; ids
  // continue from the database's. Nothing is written for them (the rows are
  // there).
  void Resume(Map map, std::vector<Map> other_maps, frame_t last_frame_id,
              point3d_t next_point_id, map_t next_map_id);

  // Extracts features from `image` (decoded from `image_file`, whose name
  // the ledger keeps as `image_path`) and tracks the frame. An unreadable
  // image, or one of another size than the camera's, gives a lost row with
  // reason unreadable_image.
  void ProcessFrame(frame_t frame_id, double timestamp, const std::string& image_path,
                    const std::string& image_file, FrameImage image);

  // Drains local mapping, moves every non-keyframe pose with its reference
  // keyframe's final pose (as ORB-SLAM's trajectory output does), and commits
  // everything to the database. Rethrows a writer or mapper error.
  void Finish();

  // Totals so far; call after Finish() for the complete run.
  StageTimes Times() const;

  // For a progress display; recovered counts frames the worker has
  // reported so far.
  FrameCounts Counts() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace slamdb
