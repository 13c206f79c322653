#include "app/slam_system.h"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <optional>
#include <thread>
#include <unordered_map>

#include "app/frame_pose_links.h"
#include "app/merged_maps.h"
#include "app/recovery_scheduler.h"
#include "app/map_loader.h"
#include "app/walk_triangulator.h"
#include "db/database_writer.h"
#include "features/orb_extractor.h"
#include "mapping/local_mapper.h"
#include "place/shipped_vocabulary.h"
#include "recovery/recovery_worker.h"
#include "scene/map_proposal.h"
#include "tracking/tracker.h"
#include "util/check.h"
#include "util/job_queue.h"
#include "util/ordered_worker.h"
#include "util/log.h"
#include "util/mutex.h"
#include "util/timer.h"

namespace slamdb {

namespace {

std::string FormatMs(double ms) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.1f", ms);
  return buf;
}

// Initializations, losses, relocalizations and recoveries, as they happen.
void LogEvent(const EventRecord& e) {
  if (!LogEnabled(LogLevel::kInfo)) return;
  std::string text = "frame " + std::to_string(e.frame_id) + ": " + ToString(e.type);
  if (e.map_id != kInvalidMapId) text += " (map " + std::to_string(e.map_id) + ")";
  if (!e.detail.empty()) text += ": " + e.detail;
  LogInfo(text);
}

// The tracker's options, with the extractor's keypoint budget (the
// predicted-pose search skips frames well short of it).
// The detail of a loop event: the two keyframes, the evidence, and the
// drift the loop shows (scale, rotation, translation in map units).
std::string DescribeLoop(const DetectedLoop& loop, const LoopCorrectionReport& correction) {
  char text[384];
  std::snprintf(text, sizeof(text),
                "keyframe %lld sees keyframe %lld again: %d matches, %d Sim(3) "
                "inliers, score %.3f; drift: scale %.3f, rotation %.2f deg, "
                "translation %.3f; %s",
                static_cast<long long>(loop.keyframe_id),
                static_cast<long long>(loop.loop_keyframe_id), loop.num_matches,
                loop.num_inliers, loop.score, loop.drift.scale,
                RotationAngleDeg(loop.drift.rotation, Eigen::Quaterniond::Identity()),
                loop.drift.translation.norm(),
                correction.corrected
                    ? ("corrected: " + std::to_string(correction.keyframes) + " keyframes in the pose graph, " +
                       std::to_string(correction.moved_keyframes) + " moved by the loop, " +
                       std::to_string(correction.merged_points) + " points merged")
                          .c_str()
                    : "not corrected");
  return text;
}

// The detail of a merge event: the maps, the evidence, the scale between
// them, and what moved.
std::string DescribeMerge(const MapMergeRecord& m, const LocalMappingReport& r) {
  char text[512];
  int n = std::snprintf(text, sizeof(text),
                        "map %lld merged into map %lld: keyframe %lld sees keyframe %lld, %d "
                        "Sim(3) inliers, scale %.3f, %d matches by projection, confirmed by "
                        "%d keyframes; %d keyframes and %d points moved, %d points made one",
                        static_cast<long long>(m.from_map_id),
                        static_cast<long long>(m.into_map_id), static_cast<long long>(m.frame_id),
                        static_cast<long long>(m.into_keyframe_id), m.num_inliers,
                        m.into_from_from.scale, r.map_merge.projection_matches,
                        r.map_merge.confirming_neighbors, r.map_merge.moved_keyframes,
                        r.map_merge.moved_points, r.map_merge.merged_points);
  const LoopCorrectionReport& w = r.weld_pose_graph;
  if (w.corrected && n > 0 && n < static_cast<int>(sizeof(text))) {
    std::snprintf(text + n, sizeof(text) - n,
                  "; %d keyframes outside the welding window followed it (pose graph of %d "
                  "keyframes, %d edges)",
                  w.moved_keyframes, w.keyframes, w.edges);
  }
  return text;
}

// The built-in vocabulary, which lives as long as the program.
std::shared_ptr<const Vocabulary> BuiltInVocabulary() {
  return std::shared_ptr<const Vocabulary>(&ShippedVocabulary(), [](const Vocabulary*) {});
}

LocalMapperOptions MapperOptionsOf(const SlamdbConfig& config, bool sequential) {
  LocalMapperOptions options = config.mapping;
  if (config.detect_loops) options.vocabulary = BuiltInVocabulary();
  // Threaded runs: neither tracking nor local mapping waits for it.
  options.global_ba_in_thread = !sequential;
  // And loop and merge detection in theirs (ORB-SLAM's LoopClosing).
  options.place_recognition_in_thread = !sequential;
  options.point_creation.temporal_min_keypoints = static_cast<int>(
      std::ceil(config.tracking.keyframes.min_keypoint_share * config.features.num_features));
  return options;
}

TrackerOptions TrackerOptionsOf(const SlamdbConfig& config) {
  TrackerOptions options = config.tracking;
  options.expected_keypoints = config.features.num_features;
  if (config.place_recognition) {
    options.relocalization.vocabulary = BuiltInVocabulary();
  }
  return options;
}

}  // namespace

struct SlamSystem::Impl {
  Impl(const SlamdbConfig& config, const Camera& camera, camera_t camera_id,
       const SlamSystemOptions& options, Database* db)
      : config(config),
        camera(camera),
        camera_id(camera_id),
        options(options),
        extractor(config.features),
        tracker(TrackerOptionsOf(config), camera, extractor.ScaleFactors(), &ids),
        mapper(MapperOptionsOf(config, options.sequential), camera, extractor.ScaleFactors(), &ids),
        writer(db, config.database, /*threaded=*/!options.sequential),
        db_path(db->path()),
        pose_links(/*chain_culled_keyframes=*/config.tracking.frames_follow_keyframes ||
                       config.tracking.frames_follow_corrections,
                   /*follow_every_move=*/config.tracking.frames_follow_keyframes) {
    if (options.recovery) {
      recovery.emplace(RecoveryOptionsOf(config), camera, extractor.ScaleFactors(),
                       MakeWalkTriangulator(camera, extractor.ScaleFactors(),
                                            config.mapping));
    }
    if (!options.sequential) {
      if (options.wait_for_mapping) {
        // Called by the mapping thread while it runs a proposal.
        mapper.PublishBeforeLocalBundleAdjustment([this] { mapping->MarkPublished(); });
      }
      mapping = std::make_unique<OrderedWorker<MapProposal>>(
          64, [this](MapProposal p) { RunMapper(std::move(p)); });
      if (recovery) {
        scheduler.emplace(options.recovery_keyframes_per_frame);
        triggers = std::make_unique<JobQueue<RecoveryTrigger>>(16);
        recovery_thread = std::thread([this] { RecoveryLoop(); });
      }
    }
  }

  ~Impl() {
    if (recovery_thread.joinable()) {
      scheduler->Lift();
      triggers->Stop();
      recovery_thread.join();
    }
    mapping.reset();  // Maps what is queued, then joins.
  }

  void RecoveryLoop() {
    while (std::optional<RecoveryTrigger> t = triggers->Pop()) {
      try {
        RunRecovery(*t);
      } catch (...) {
        scheduler->WorkerFailed(std::current_exception());
        triggers->Stop();
      }
      scheduler->TriggerDone();
    }
  }

  // Writes the worker's outcomes frame by frame and hands its keyframes to
  // local mapping (waiting for each, so the worker goes on with it).
  class Sink : public RecoverySink {
   public:
    Sink(Impl* impl, MapSnapshot map) : impl_(impl), map_(std::move(map)) {}

    void FrameDone(const RecoveryTrigger& trigger,
                   const FrameRecovery& f) override {
      {
        // The worker's map may have been merged since its snapshot.
        MutexLock lock(&impl_->merged_maps.mutex());
        FrameRecovery moved_f = f;
        const map_t map_id =
            impl_->merged_maps.MoveToSurvivor(trigger.map_id, &moved_f.cam_from_world);
        impl_->writer.Push([moved_f, map_id](Database& db) {
          WriteFrameRecovery(moved_f, map_id, &db);
        });
        if (f.recovered && !f.is_keyframe && f.best_keyframe != kInvalidFrameId &&
            map_->HasKeyframe(f.best_keyframe)) {
          // Its final pose follows the keyframe, as a tracked frame's does.
          impl_->AddFrameLink(f.frame_id, trigger.map_id, f.cam_from_world, f.best_keyframe,
                              map_->keyframe(f.best_keyframe).cam_from_world);
        }
      }
      MutexLock lock(&impl_->times_mutex);
      StageTimes& t = impl_->times;
      ++t.recovery_frames;
      t.recovered_frames += f.recovered;
      t.recovery_keyframes += f.is_keyframe;
      if (f.is_keyframe) {
        t.recover_keyframe_ms += f.recover_ms;
        keyframe_registration_ms_ = f.recover_ms;  // AddKeyframe follows.
      }
      t.recover_ms += f.recover_ms;
      t.max_recover_ms = std::max(t.max_recover_ms, f.recover_ms);
      if (f.recovered && !f.is_keyframe) {
        ++t.recovered_non_keyframes;
        t.recover_non_keyframe_ms += f.recover_ms;
        t.max_recover_non_keyframe_ms =
            std::max(t.max_recover_non_keyframe_ms, f.recover_ms);
      }
    }

    MapSnapshot AddKeyframe(const RecoveryTrigger& trigger,
                            Keyframe keyframe) override {
      // Threaded (the worker's own thread): a grant of the scheduler.
      RecoveryScheduler* scheduler = impl_->scheduler ? &*impl_->scheduler : nullptr;
      if (scheduler) scheduler->TakeKeyframeAllowance();
      struct Release {
        RecoveryScheduler* scheduler;
        ~Release() {
          if (scheduler) scheduler->ReleaseKeyframeAllowance();
        }
      } release{scheduler};
      const Timer timer;
      const int64_t ticket = impl_->SendProposal(
          KeyframeProposal{trigger.map_id, std::move(keyframe)});
      impl_->WaitForProposal(ticket);
      // The worker goes on in its map's frame: a snapshot of another map (a
      // merge or a new map since) would mix two frames; its proposals to
      // a merged map reach the survivor anyway.
      const MapSnapshot latest = impl_->mapper.Snapshot();
      if (latest != nullptr && latest->id() == map_->id()) map_ = latest;
      const double mapping_ms = timer.ElapsedMs();
      MutexLock lock(&impl_->times_mutex);
      StageTimes& t = impl_->times;
      t.recovery_keyframe_ms += mapping_ms;
      t.max_recover_keyframe_ms = std::max(
          t.max_recover_keyframe_ms, keyframe_registration_ms_ + mapping_ms);
      return map_;
    }

   private:
    Impl* const impl_;
    MapSnapshot map_;
    // recover_ms of the frame FrameDone last reported as a keyframe.
    double keyframe_registration_ms_ = 0;
  };

  // Recovers the untracked frames before the trigger, between events
  // recovery_start and recovery_end.
  void RunRecovery(const RecoveryTrigger& trigger) {
    writer.Flush();  // The worker reads committed rows.
    const MapSnapshot map = mapper.Snapshot();
    if (map == nullptr || map->id() != trigger.map_id) return;
    const Database reader(db_path, Database::Mode::kReadOnly);
    const std::optional<FrameRow> before =
        trigger.frame_id > 0 ? reader.ReadFrameRow(trigger.frame_id - 1)
                             : std::nullopt;
    if (!before || (before->status != FrameStatus::kLost &&
                    before->frame_id != trigger.reference_frame_id)) {
      return;  // Nothing untracked right before the trigger.
    }
    const EventRecord start{EventType::kRecoveryStart, trigger.frame_id,
                            trigger.map_id,
                            std::string("untracked frames before frame ") +
                                std::to_string(trigger.frame_id) + " (" +
                                ToString(trigger.cause) + ")"};
    writer.Push([start](Database& db) { db.WriteEvent(start); });
    Sink sink(this, map);
    const RecoveryReport report = recovery->Recover(trigger, map, reader, &sink);
    const EventRecord end{EventType::kRecoveryEnd, trigger.frame_id,
                          trigger.map_id, report.Summary()};
    LogEvent(end);
    writer.Push([end](Database& db) { db.WriteEvent(end); });
    MutexLock lock(&times_mutex);
    ++times.recovery_runs;
  }

  // Starts recovery for the (re)initialization or relocalization `out`
  // reports, if any.
  void MaybeRecover(frame_t frame_id, const TrackOutput& out) {
    if (!recovery) return;
    for (const EventRecord& e : out.events) {
      if (e.type != EventType::kInit && e.type != EventType::kReinit &&
          e.type != EventType::kRelocalization) {
        continue;
      }
      RecoveryTrigger t;
      t.cause = e.type;
      t.frame_id = frame_id;
      t.map_id = e.map_id;
      if (e.type != EventType::kRelocalization && !out.row_updates.empty()) {
        t.reference_frame_id = out.row_updates.front().frame_id;
      }
      if (options.sequential) {
        RunRecovery(t);
        continue;
      }
      scheduler->TriggerSent();
      if (!triggers->Push(t)) RethrowMapperError();
    }
  }

  void RethrowMapperError() {
    if (mapping) mapping->RethrowError();
    if (scheduler) {
      if (std::exception_ptr e = scheduler->error()) std::rethrow_exception(e);
    }
  }

  // Blocks until local mapping has applied every proposal sent so far.
  void WaitForMapper() {
    if (mapping) mapping->WaitForAll();
  }

  bool MappingIdle() { return !mapping || mapping->Idle(); }

  // A global BA finished in its thread (threaded runs; with `wait`, the
  // running one) reaches the map, the database and the frames' links.
  void TakeGlobalBa(bool wait) {
    std::optional<LocalMapper::GlobalBaChange> change = mapper.TakeGlobalBundleAdjustment(wait);
    if (!change) return;
    ApplyDelta(std::move(change->delta));
    MutexLock lock(&times_mutex);
    times.global_bas += change->summary.ran;
    times.global_ba_ms += change->ms;
  }

  // What the place recognition thread found (threaded runs; with `wait`,
  // for every keyframe sent), applied by local mapping, reaches the
  // database: a loop's correction, a merge.
  void TakePlaces(bool wait) {
    for (LocalMapper::PlaceChange& change : mapper.TakePlaceRecognitions(wait)) {
      const Timer timer;
      ApplyDelta(std::move(change.delta));
      if (change.merge) ApplyMerge(std::move(*change.merge), change.report);
      MutexLock lock(&times_mutex);
      times.mapping_ms += timer.ElapsedMs();
      CountPlaces(change.report);
    }
  }

  // Local mapping of one proposal, timed.
  void RunMapper(MapProposal proposal) {
    TakeGlobalBa(/*wait=*/false);
    TakePlaces(/*wait=*/false);
    const Timer timer;
    ApplyDelta(mapper.Process(std::move(proposal)));
    const LocalMappingReport& r = mapper.LastReport();
    if (std::optional<LocalMapper::MergeChange> merge = mapper.TakeMerge()) {
      ApplyMerge(std::move(*merge), r);
    }
    MutexLock lock(&times_mutex);
    ++times.mapping_jobs;
    times.mapping_ms += timer.ElapsedMs();
    if (r.keyframe_id != kInvalidFrameId) ++times.mapping_keyframes;
    times.insert_ms += r.insert_ms;
    times.point_culling_ms += r.point_culling_ms;
    times.creation_ms += r.creation_ms;
    times.fusion_ms += r.fusion_ms;
    times.local_ba_ms += r.local_ba_ms;
    times.keyframe_culling_ms += r.keyframe_culling_ms;
    times.snapshot_ms += r.snapshot_ms;
    times.local_bas_stopped += r.local_ba.stopped;
    if (r.local_ba.ran) {
      ++times.local_bas;
      times.ba_free_keyframes += r.local_ba.num_free_keyframes;
      times.ba_fixed_keyframes += r.local_ba.num_fixed_keyframes;
      times.ba_points += r.local_ba.num_points;
      times.ba_observations += r.local_ba.num_observations;
    }
    if (!options.sequential) return;  // Place recognition: TakePlaces.
    CountPlaces(r);
  }

  // The place recognition figures of a report: its time, the log line, the
  // loop event, the global BA run inline.
  void CountPlaces(const LocalMappingReport& r) REQUIRES(times_mutex) {
    times.loop_detection_ms += r.loop_detection_ms;
    if (r.keyframe_id != kInvalidFrameId && LogEnabled(LogLevel::kDebug)) {
      const LoopDetectionStats& l = r.loop_stats;
      LogDebug("keyframe " + std::to_string(r.keyframe_id) + " of map " +
               std::to_string(r.map_id) + ": place recognition: " +
               std::to_string(l.candidates) + " loop candidates (" +
               std::to_string(l.consistent_candidates) + " consistent), " +
               std::to_string(l.merge_candidates) + " merge candidates (" +
               std::to_string(l.consistent_merge_candidates) + " consistent, " +
               std::to_string(l.merge_checks_failed) + " failed the check by projection)");
    }
    if (r.loop) {
      ++times.loops_detected;
      times.loops_corrected += r.loop_correction.corrected ? 1 : 0;
      const EventRecord e{EventType::kLoop, r.loop->keyframe_id, r.map_id,
                          DescribeLoop(*r.loop, r.loop_correction)};
      writer.Push([e](Database& db) { db.WriteEvent(e); });
    }
    times.global_bas += r.global_ba.ran;
    times.global_ba_ms += r.global_ba_ms;
  }

  // Hands a proposal to local mapping and returns its ticket (0 in
  // sequential mode, where it is applied at once). The tracker and the
  // recovery worker both send.
  int64_t SendProposal(MapProposal proposal) {
    if (!mapping) {
      RunMapper(std::move(proposal));
      return 0;
    }
    return mapping->Send(std::move(proposal));
  }

  // Blocks until local mapping has applied the proposal of `ticket`.
  void WaitForProposal(int64_t ticket) {
    if (mapping) mapping->WaitFor(ticket);
  }

  // Turns one map change into database writes (one writer job, so a map
  // change lands in one transaction) and remembers keyframe poses.
  void ApplyDelta(MapDelta delta) {
    if (delta.empty()) return;
    // A corrected keyframe's local moves first (followed or not, as set),
    // then the correction, which its frames always follow.
    std::map<frame_t, Rigid3d> corrected(delta.corrected_keyframes.begin(),
                                         delta.corrected_keyframes.end());
    for (const auto& [frame_id, pose] : delta.keyframe_poses) {
      auto before = corrected.find(frame_id);
      if (before != corrected.end()) {
        pose_links.SetKeyframePose(frame_id, delta.map_id, before->second);
        pose_links.SetKeyframePose(frame_id, delta.map_id, pose,
                                   FramePoseLinks::Move::kCorrection);
      } else {
        pose_links.SetKeyframePose(frame_id, delta.map_id, pose);
      }
    }
    for (frame_t id : delta.erased_keyframes) pose_links.EraseKeyframe(id);
    writer.PushMapDelta(std::move(delta));
  }

  // A merge: frames and points of the merged map move in the database
  // (frame rows pushed later are moved by merged_maps), then the surviving
  // map's delta.
  void ApplyMerge(LocalMapper::MergeChange merge, const LocalMappingReport& r) {
    const MapMergeRecord record = merge.record;
    const EventRecord e{EventType::kMerge, record.frame_id, record.into_map_id,
                        DescribeMerge(record, r)};
    LogEvent(e);
    {
      MutexLock lock(&merged_maps.mutex());
      merged_maps.Add(record.from_map_id, record.into_map_id, record.into_from_from);
      pose_links.MergeMap(record.from_map_id, record.into_map_id, record.into_from_from);
      writer.Push([record, e](Database& db) {
        db.WriteMapMerge(record);
        db.WriteEvent(e);
      });
    }
    ApplyDelta(std::move(merge.delta));
    MutexLock lock(&times_mutex);
    ++times.merges;
  }

  // The tracker's rows of one frame (the row updates, then the frame), each
  // moved to the surviving map if its map was merged since the tracker's
  // snapshot, and the frame's link to its reference keyframe; returns the
  // frame's map.
  map_t PushFrameRows(const std::vector<TrackOutput::RowUpdate>& row_updates,
                      const MapSnapshot& snapshot, FrameRecord record) {
    MutexLock lock(&merged_maps.mutex());
    for (TrackOutput::RowUpdate u : row_updates) {
      u.map_id = merged_maps.MoveToSurvivor(u.map_id, &u.cam_from_world);
      writer.Push([u](Database& db) {
        db.UpdateFrameTracked(u.frame_id, u.map_id, u.cam_from_world, u.is_keyframe);
      });
    }
    if (record.status == FrameStatus::kTracked && !record.is_keyframe &&
        record.cam_from_world && record.reference_keyframe_id != kInvalidFrameId) {
      if (auto kf = KeyframePose(record.reference_keyframe_id, snapshot)) {
        AddFrameLink(record.frame_id, record.map_id, *record.cam_from_world,
                     record.reference_keyframe_id, *kf);
      }
    }
    merged_maps.MoveToSurvivor(&record);
    const map_t map_id = record.map_id;
    writer.PushFrame(std::move(record));
    return map_id;
  }

  // Links a frame to a keyframe, both posed in map `map_id` (a merge since
  // scales the link to the surviving map's units).
  void AddFrameLink(frame_t frame_id, map_t map_id, const Rigid3d& cam_from_world,
                    frame_t keyframe_id, const Rigid3d& keyframe_from_world)
      REQUIRES(merged_maps.mutex()) {
    Rigid3d link = cam_from_world * keyframe_from_world.Inverse();
    const auto [survivor, moved] = merged_maps.Survivor(map_id);
    link.translation *= moved.scale;
    pose_links.AddFrameLink(frame_id, keyframe_id, link, survivor);
  }

  std::optional<Rigid3d> KeyframePose(frame_t id, const MapSnapshot& map) {
    if (map && map->HasKeyframe(id)) return map->keyframe(id).cam_from_world;
    return pose_links.KeyframePose(id);
  }

  void Resume(Map map, std::vector<Map> other_maps, frame_t last_frame_id,
              point3d_t next_point_id, map_t next_map_id) {
    ids.Reserve(next_point_id, next_map_id);
    // The other maps first: each map added to the atlas becomes the active
    // one, and `map` must end so.
    other_maps.push_back(std::move(map));
    for (Map& m : other_maps) {
      for (const auto& [id, kf] : m.keyframes()) {
        pose_links.SetKeyframePose(id, m.id(), kf.cam_from_world);
      }
      // No proposal is queued yet, so the mapper thread is idle: the map
      // owner is called from here. Its delta is dropped: the rows exist.
      mapper.Process(InitialMapProposal{std::move(m), MapReason::kResume});
    }
    tracker.ResumeLost(mapper.Snapshot(), last_frame_id);
  }

  // One live frame in the stage totals and counts: `tracked` rows turned
  // tracked, the frame's map (kInvalidMapId: none).
  void CountFrame(int64_t tracked, map_t map_id, double read_ms, double extract_ms,
                  double track_ms, const TrackTimings& t) {
    MutexLock lock(&times_mutex);
    ++times.frames;
    ++counts.frames;
    counts.tracked += tracked;
    if (map_id != kInvalidMapId) counts.map_id = map_id;
    times.read_ms += read_ms;
    times.extract_ms += extract_ms;
    times.initialize_ms += t.initialize_ms;
    times.frame_ms += t.frame_ms;
    times.local_map_ms += t.local_map_ms;
    times.search_ms += t.search_ms;
    times.pose_ms += t.pose_ms;
    times.relocalize_ms += t.relocalize_ms;
    times.keyframe_ms += t.keyframe_ms;
    times.track_ms += track_ms;
  }

  // An image of another size than the camera's is unreadable for the run:
  // one odd image mid-sequence costs that frame, not the run.
  void CheckImageSize(FrameImage* image) const {
    if (!image->readable()) return;
    const cv::Mat& grey = image->grey;
    if (grey.cols == camera.width && grey.rows == camera.height) return;
    image->error = "image is " + std::to_string(grey.cols) + "x" + std::to_string(grey.rows) +
                   ", the camera " + std::to_string(camera.width) + "x" +
                   std::to_string(camera.height);
    image->grey.release();
  }

  void ProcessFrame(frame_t frame_id, double timestamp, const std::string& image_path,
                    const std::string& image_file, FrameImage image) {
    RethrowMapperError();
    if (scheduler) scheduler->CloseKeyframeWindow();
    // options.wait_for_mapping: the last frame's keyframe points first. Not
    // part of this frame's track time, as the frame is not due yet.
    if (keyframe_ticket > 0) {
      const Timer wait;
      // Its points are in the snapshot: it is done, or published before its
      // local bundle adjustment.
      mapping->WaitForPublished(keyframe_ticket);
      keyframe_ticket = 0;
      MutexLock lock(&times_mutex);
      times.mapping_wait_ms += wait.ElapsedMs();
      ++times.mapping_waits;
    }
    Frame frame;
    frame.id = frame_id;
    frame.timestamp = timestamp;
    frame.image_path = image_path;
    CheckImageSize(&image);
    const Timer total;
    if (image.readable()) {
      const Timer extract;
      auto features = std::make_shared<FrameFeatures>();
      extractor.Extract(image.grey, camera, &features->keypoints,
                        &features->descriptors);
      frame.features = std::move(features);
      frame.extract_ms = extract.ElapsedMs();
    }
    const LocalMapper::AtlasSnapshots maps = mapper.Snapshots();
    const MapSnapshot& snapshot = maps.active;
    TrackOutput out = tracker.Track(frame, snapshot, maps.others, MappingIdle());
    if (out.keyframe_deferred) mapper.StopLocalBundleAdjustment();

    FrameRecord& record = out.record;
    record.frame_id = frame_id;
    record.camera_id = camera_id;
    record.timestamp = timestamp;
    record.image_path = image_path;
    if (frame.features && record.keypoints.empty()) {
      record.keypoints = frame.features->keypoints;
      record.descriptors = frame.features->descriptors;
    }
    record.extract_ms = frame.extract_ms;
    record.track_ms = total.ElapsedMs();
    const double record_track_ms = record.track_ms;

    // Parents before children: a new map's row, then the rows it changes,
    // then this frame, its events, and last the map changes.
    bool new_map = false;
    for (const MapProposal& p : out.proposals) {
      if (const auto* init = std::get_if<InitialMapProposal>(&p)) {
        MapRecord map;
        map.map_id = init->map.id();
        map.created_frame_id = frame_id;
        map.reason = init->reason;
        writer.Push([map](Database& db) { db.WriteMap(map); });
        new_map = true;
      }
    }
    if (!image.readable()) LogWarning(image_file + ": " + image.error + " (frame lost)");
    if (LogEnabled(LogLevel::kDebug)) {
      LogDebug("frame " + std::to_string(frame_id) + ": " + ToString(record.status) +
               (record.status == FrameStatus::kTracked
                    ? ""
                    : std::string(" (") + ToString(record.reason) + ")") +
               ", " + std::to_string(record.num_matched_points) + " map points, " +
               FormatMs(record_track_ms) + " ms");
    }
    const bool frame_tracked = record.status == FrameStatus::kTracked;
    const map_t frame_map = PushFrameRows(out.row_updates, snapshot, std::move(record));
    for (const EventRecord& e : out.events) {
      LogEvent(e);
      writer.Push([e](Database& db) { db.WriteEvent(e); });
    }
    // The reference frame of a new map turns tracked with this frame.
    CountFrame(frame_tracked + static_cast<int64_t>(out.row_updates.size()), frame_map,
               image.read_ms, frame.extract_ms, record_track_ms, out.timings);
    for (MapProposal& p : out.proposals) {
      const bool keyframe = std::holds_alternative<KeyframeProposal>(p);
      const int64_t ticket = SendProposal(std::move(p));
      if (keyframe && options.wait_for_mapping && !options.sequential) {
        keyframe_ticket = ticket;
      }
    }
    // The tracker (and recovery) need a new map in the next snapshot.
    if (new_map) WaitForMapper();
    MaybeRecover(frame_id, out);
    if (scheduler) scheduler->AfterLiveFrame();
  }

  void Finish() {
    WaitForMapper();
    if (scheduler) scheduler->Lift();  // No more live frames.
    if (recovery_thread.joinable()) {
      triggers->Stop();  // Pop drains what is queued.
      recovery_thread.join();
    }
    WaitForMapper();  // Keyframes recovery sent.
    RethrowMapperError();
    // Local mapping is idle: this thread may act for it. The last
    // recognitions first: a loop or merge they apply starts a global BA.
    TakePlaces(/*wait=*/true);
    TakeGlobalBa(/*wait=*/true);
    // Non-keyframes and culled keyframes follow their keyframes' final poses.
    std::vector<std::pair<frame_t, Rigid3d>> updates = pose_links.FinalPoses();
    writer.Push([updates = std::move(updates)](Database& db) {
      for (const auto& [frame_id, pose] : updates) db.UpdateFramePose(frame_id, pose);
      db.MarkRunFinished();  // The run is complete with this transaction.
    });
    writer.Close();
  }

  StageTimes Times() {
    MutexLock lock(&times_mutex);
    StageTimes t = times;
    t.db_write_ms = writer.busy_ms();
    t.db_write_cpu_ms = writer.busy_cpu_ms();
    t.db_checkpoints = writer.checkpoints();
    t.db_checkpoint_ms = writer.checkpoint_ms();
    return t;
  }

  FrameCounts Counts() {
    MutexLock lock(&times_mutex);
    FrameCounts c = counts;
    c.recovered = times.recovered_frames;
    c.lost = c.frames - c.tracked - c.recovered;
    return c;
  }

  SlamdbConfig config;
  Camera camera;
  camera_t camera_id;
  SlamSystemOptions options;
  OrbExtractor extractor;
  IdSource ids;
  Tracker tracker;
  LocalMapper mapper;
  DatabaseWriter writer;
  const std::string db_path;
  std::optional<RecoveryWorker> recovery;

  // Keyframe poses (kept after culling) and the links of tracked and
  // recovered non-keyframes to them; thread-safe.
  FramePoseLinks pose_links;
  // Merges so far, for rows of merged maps pushed after their merge.
  MergedMaps merged_maps;

  // Threaded recovery.
  std::unique_ptr<JobQueue<RecoveryTrigger>> triggers;
  std::thread recovery_thread;
  // When its keyframes may reach local mapping; its error.
  std::optional<RecoveryScheduler> scheduler;

  // Threaded local mapping (null in sequential mode).
  std::unique_ptr<OrderedWorker<MapProposal>> mapping;
  // options.wait_for_mapping: the ticket of the last frame's keyframe, whose
  // points the next frame waits for (0: none).
  int64_t keyframe_ticket = 0;

  // Stage totals, written by the tracker and the mapper thread.
  Mutex times_mutex;
  StageTimes times GUARDED_BY(times_mutex);
  FrameCounts counts GUARDED_BY(times_mutex);  // Recovered and lost unset.
};

SlamSystem::SlamSystem(const SlamdbConfig& config, const Camera& camera,
                       camera_t camera_id, const SlamSystemOptions& options,
                       Database* db)
    : impl_(std::make_unique<Impl>(config, camera, camera_id, options, db)) {}

SlamSystem::~SlamSystem() = default;

void SlamSystem::ProcessFrame(frame_t frame_id, double timestamp,
                              const std::string& image_path, const std::string& image_file,
                              FrameImage image) {
  impl_->ProcessFrame(frame_id, timestamp, image_path, image_file, std::move(image));
}

void SlamSystem::Resume(Map map, std::vector<Map> other_maps, frame_t last_frame_id,
                        point3d_t next_point_id, map_t next_map_id) {
  impl_->Resume(std::move(map), std::move(other_maps), last_frame_id, next_point_id,
                next_map_id);
}

void SlamSystem::Finish() { impl_->Finish(); }

StageTimes SlamSystem::Times() const { return impl_->Times(); }

FrameCounts SlamSystem::Counts() const { return impl_->Counts(); }

}  // namespace slamdb
