// The SLAM pipeline wired together: image reading and ORB extraction, the
// tracker, the map owner (local mapping), and the database writer. Every
// input frame produces one ledger row whatever happened.
//
// Threads: in threaded mode local mapping runs in its own thread fed by a
// bounded queue of proposals, and the database writer runs in its own
// thread; the caller's thread reads, extracts and tracks. Sequential mode
// runs every stage in the caller's thread, in order, deterministically.
//
// Thread safety: ProcessFrame() and Finish() from one thread.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "app/config.h"
#include "db/database.h"
#include "geometry/camera.h"

namespace slamdb {

struct SlamSystemOptions {
  bool sequential = false;
};

class SlamSystem {
 public:
  // `db` must be an empty, freshly created database that outlives the
  // system; the run and camera rows are written by the caller.
  SlamSystem(const SlamdbConfig& config, const Camera& camera,
             camera_t camera_id, const SlamSystemOptions& options,
             Database* db);
  ~SlamSystem();

  // Reads `image_file`, extracts features and tracks the frame. An unreadable
  // image gives a lost row with reason unreadable_image.
  void ProcessFrame(frame_t frame_id, double timestamp,
                    const std::string& image_path,
                    const std::string& image_file);

  // Drains local mapping, moves every non-keyframe pose with its reference
  // keyframe's final pose (as ORB-SLAM's trajectory output does), and commits
  // everything to the database. Rethrows a writer or mapper error.
  void Finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace slamdb
