#include "mapping/place_recognition_worker.h"

#include <utility>

#include "util/check.h"
#include "util/timer.h"

namespace slamdb {

PlaceRecognitionWorker::PlaceRecognitionWorker(std::unique_ptr<LoopDetector> detector,
                                               bool in_thread)
    : detector_(std::move(detector)), in_thread_(in_thread), commands_(256) {
  THROW_CHECK(detector_ != nullptr);
  if (in_thread_) thread_ = std::thread([this] { Loop(); });
}

PlaceRecognitionWorker::~PlaceRecognitionWorker() {
  commands_.Stop();
  if (thread_.joinable()) thread_.join();
}

std::optional<Recognition> PlaceRecognitionWorker::Run(Command command) {
  if (auto* index = std::get_if<IndexCommand>(&command)) {
    for (frame_t id : index->keyframe_ids) detector_->Process(*index->map, id);
  } else if (auto* erase = std::get_if<EraseCommand>(&command)) {
    for (frame_t id : erase->keyframe_ids) detector_->Erase(id);
  } else if (auto* merged = std::get_if<MergedCommand>(&command)) {
    detector_->MapMerged(merged->from, merged->into);
  } else {
    auto& recognize = std::get<RecognizeCommand>(command);
    const Timer timer;
    std::vector<const Map*> others;
    for (const MapSnapshot& map : recognize.others) others.push_back(map.get());
    Recognition r;
    r.map_id = recognize.map->id();
    r.keyframe_id = recognize.keyframe_id;
    r.found = detector_->Recognize(*recognize.map, recognize.keyframe_id, others, &r.stats);
    r.ms = timer.ElapsedMs();
    return r;
  }
  return std::nullopt;
}

void PlaceRecognitionWorker::Send(Command command) {
  {
    MutexLock lock(&mutex_);
    if (error_) std::rethrow_exception(error_);
    ++sent_;
  }
  THROW_CHECK(commands_.Push(std::move(command)));
}

void PlaceRecognitionWorker::Loop() {
  while (std::optional<Command> command = commands_.Pop()) {
    std::optional<Recognition> result;
    std::exception_ptr error;
    bool failed = false;
    {
      MutexLock lock(&mutex_);
      failed = error_ != nullptr;
    }
    if (!failed) {
      try {
        result = Run(std::move(*command));
      } catch (...) {
        error = std::current_exception();
      }
    }
    MutexLock lock(&mutex_);
    if (error && !error_) error_ = error;
    if (result) results_.push_back(std::move(*result));
    ++done_;
    done_cv_.SignalAll();
  }
}

std::optional<Recognition> PlaceRecognitionWorker::Submit(Command command) {
  if (!in_thread_) return Run(std::move(command));
  Send(std::move(command));
  return std::nullopt;
}

void PlaceRecognitionWorker::Index(MapSnapshot map, std::vector<frame_t> keyframe_ids) {
  THROW_CHECK(map != nullptr);
  Submit(IndexCommand{std::move(map), std::move(keyframe_ids)});
}

void PlaceRecognitionWorker::Erase(std::vector<frame_t> keyframe_ids) {
  if (keyframe_ids.empty()) return;
  Submit(EraseCommand{std::move(keyframe_ids)});
}

void PlaceRecognitionWorker::MapMerged(map_t from, map_t into) { Submit(MergedCommand{from, into}); }

std::optional<Recognition> PlaceRecognitionWorker::Recognize(MapSnapshot map,
                                                             frame_t keyframe_id,
                                                             std::vector<MapSnapshot> others) {
  THROW_CHECK(map != nullptr);
  return Submit(RecognizeCommand{std::move(map), keyframe_id, std::move(others)});
}

std::vector<Recognition> PlaceRecognitionWorker::Take(bool wait) {
  MutexLock lock(&mutex_);
  if (wait) {
    while (!(done_ >= sent_ || error_)) done_cv_.Wait(&mutex_);
  }
  if (error_) std::rethrow_exception(error_);
  return std::exchange(results_, {});
}

bool PlaceRecognitionWorker::Pending() const {
  MutexLock lock(&mutex_);
  return done_ < sent_ || !results_.empty();
}

}  // namespace slamdb
