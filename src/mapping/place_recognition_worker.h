// Place recognition (loop and merge detection, loop_detection.h) in a thread
// of its own, as ORB-SLAM's LoopClosing thread detects, beside local mapping.
// The map owner sends it, in order, what its keyframe database must know
// (keyframes indexed, erased, maps merged) and the keyframes to recognize,
// each with an immutable snapshot of its map and of the atlas's other maps
// (made after the keyframe's local mapping); it picks up what was recognized
// with Take() and applies it to the live maps (the correction, the merge),
// checking first that what the recognition names is still there.
//
// With `in_thread` false (--sequential) every call runs at once in the
// caller's thread, and Recognize returns its result: the same commands in
// the same order, so a run stays deterministic.
//
// Thread safety: the methods from one thread (the map owner's); the
// detector is touched only by the worker's thread (or, inline, the caller).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <thread>
#include <variant>
#include <vector>

#include "mapping/loop_detection.h"
#include "scene/map_proposal.h"
#include "util/job_queue.h"
#include "util/mutex.h"

namespace slamdb {

// What Recognize found for one keyframe.
struct Recognition {
  map_t map_id = kInvalidMapId;
  frame_t keyframe_id = kInvalidFrameId;
  PlaceRecognitionResult found;
  LoopDetectionStats stats;
  double ms = 0;  // In the worker.
};

class PlaceRecognitionWorker {
 public:
  PlaceRecognitionWorker(std::unique_ptr<LoopDetector> detector, bool in_thread);
  // Runs what is queued, then joins.
  ~PlaceRecognitionWorker();
  PlaceRecognitionWorker(const PlaceRecognitionWorker&) = delete;
  PlaceRecognitionWorker& operator=(const PlaceRecognitionWorker&) = delete;

  // LoopDetector::Process for each of `keyframe_ids` of `map` (its loops
  // are not looked at: a new map's first keyframes).
  void Index(MapSnapshot map, std::vector<frame_t> keyframe_ids);
  // LoopDetector::Erase for each.
  void Erase(std::vector<frame_t> keyframe_ids);
  // LoopDetector::MapMerged.
  void MapMerged(map_t from, map_t into);
  // LoopDetector::Recognize of `keyframe_id` of `map` against `others` (no
  // merge looked for when empty). Inline: returns the recognition; in a
  // thread: nullopt, and Take() gives it once it has run.
  std::optional<Recognition> Recognize(MapSnapshot map, frame_t keyframe_id,
                                       std::vector<MapSnapshot> others);
  // The recognitions done since the last call, in order; with `wait`,
  // after every command sent so far has run. Rethrows what a command threw
  // (the worker runs nothing after it).
  std::vector<Recognition> Take(bool wait) EXCLUDES(mutex_);
  // Commands sent and not yet run, or recognitions not yet taken.
  bool Pending() const EXCLUDES(mutex_);

 private:
  struct IndexCommand {
    MapSnapshot map;
    std::vector<frame_t> keyframe_ids;
  };
  struct EraseCommand {
    std::vector<frame_t> keyframe_ids;
  };
  struct MergedCommand {
    map_t from, into;
  };
  struct RecognizeCommand {
    MapSnapshot map;
    frame_t keyframe_id;
    std::vector<MapSnapshot> others;
  };
  using Command = std::variant<IndexCommand, EraseCommand, MergedCommand, RecognizeCommand>;

  // Runs one command on the detector; a RecognizeCommand's result.
  std::optional<Recognition> Run(Command command);
  // Inline: Run; in a thread: queued (Send), nothing returned.
  std::optional<Recognition> Submit(Command command);
  void Send(Command command) EXCLUDES(mutex_);
  void Loop() EXCLUDES(mutex_);

  const std::unique_ptr<LoopDetector> detector_;
  const bool in_thread_;
  mutable Mutex mutex_;
  CondVar done_cv_;
  int64_t sent_ GUARDED_BY(mutex_) = 0;
  int64_t done_ GUARDED_BY(mutex_) = 0;
  std::vector<Recognition> results_ GUARDED_BY(mutex_);
  std::exception_ptr error_ GUARDED_BY(mutex_);
  JobQueue<Command> commands_;
  std::thread thread_;  // Last: starts once the rest is built.
};

}  // namespace slamdb
