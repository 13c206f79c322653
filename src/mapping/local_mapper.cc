#include "mapping/local_mapper.h"

#include <algorithm>
#include <atomic>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "mapping/atlas.h"
#include "mapping/global_ba.h"
#include "mapping/map_editor.h"
#include "mapping/mapping_context.h"
#include "mapping/place_recognition_worker.h"
#include "util/check.h"
#include "util/background_task.h"
#include "util/mutex.h"
#include "util/timer.h"

namespace slamdb {

bool LocalMapperOptions::Check() const {
  return min_covisibility_weight >= 1 && min_observations_after_erase >= 1 &&
         min_keyframes_for_local_ba >= 2 && point_culling.Check() &&
         point_creation.Check() && fusion.Check() && local_ba.Check() &&
         keyframe_culling.Check() && loop_detection.Check() && loop_correction.Check() &&
         map_merge.Check() && global_ba_options.Check() &&
         (vocabulary == nullptr || !vocabulary->empty());
}

using MergeChange = LocalMapper::MergeChange;

namespace {

// The live map as a snapshot that does not own it, for inline place
// recognition (which runs before the map changes again).
MapSnapshot Unowned(const Map& map) { return MapSnapshot(MapSnapshot(), &map); }

}  // namespace

struct LocalMapper::Impl {
  Impl(const LocalMapperOptions& o, const Camera& camera,
       const std::vector<double>& scale_factors, IdSource* id_source)
      : options(o),
        context(MappingContext::Create(camera, scale_factors,
                                       o.min_covisibility_weight)),
        ids(id_source) {
    if (o.vocabulary != nullptr) {
      LoopDetectionOptions detection = o.loop_detection;
      // A recognition too weak to merge does not stop the search.
      detection.min_merge_inliers = o.map_merge.min_inliers;
      // Nor does a loop too weak to correct.
      if (o.correct_loops) detection.min_loop_inliers = o.loop_correction.min_inliers;
      places = std::make_unique<PlaceRecognitionWorker>(
          std::make_unique<LoopDetector>(detection, o.vocabulary, context),
          o.place_recognition_in_thread);
    }
  }

  MapDelta ProcessInitialMap(InitialMapProposal proposal);
  MapDelta ProcessKeyframe(KeyframeProposal proposal);
  MapDelta ProcessPointStats(const PointStatsProposal& proposal);
  // Replaces the proposal's point ids by the live points they stand for.
  void ResolvePointIds(const MapEntry& entry, Keyframe* keyframe);
  // The map of the atlas a proposal for `map_id` goes to (the map it was
  // merged into, if it was), and the move of its poses (identity if none).
  map_t LiveMap(map_t map_id, Sim3d* live_from_proposed) const;
  // Step 7 for keyframe kf_id of `entry`: merge, or loop and correction
  // (in a thread: queued for after the keyframe's publication).
  void RecognizePlace(MapEntry& entry, frame_t kf_id, MapEditor* editor);
  // The queued step 7, with the snapshots just published.
  void SendQueuedRecognition();
  // What place recognition found for kf_id of `entry`: report.merge (made
  // by the caller) or report.loop, corrected here.
  void ApplyRecognition(MapEntry& entry, frame_t kf_id, PlaceRecognitionResult found,
                        MapEditor* editor);
  // A recognition from the thread applied to the live maps, when what it
  // names is still there; false when it is stale.
  bool ApplyThreadRecognition(Recognition r, MapDelta* delta);
  // The global BA after a loop or a merge (options.global_ba).
  void AdjustWholeMap(const MapEntry& entry, MapEditor* editor);
  // Moves the active map into report.merge's map (see TakeMerge).
  void MergeActiveMap(map_t from_id, frame_t kf_id);
  // After the welding BA: the merged keyframes it did not move follow those
  // it did (`before`: their poses before it).
  void FollowWeldingWindow(const std::unordered_map<frame_t, Rigid3d>& before,
                           MapEditor* editor);
  // Copies the active map into a new snapshot.
  void Publish();
  // Brings the other maps' snapshots to the atlas: maps no longer there or
  // now active dropped, new ones and `changed` copied.
  void PublishOthers(map_t changed);
  // A tracker proposal for another map than the active one activates it.
  void ActivateForTracker(map_t map_id);

  const LocalMapperOptions options;
  const MappingContext context;
  IdSource* const ids;
  Atlas atlas;
  LocalMappingReport report;

  // See PublishBeforeLocalBundleAdjustment (empty: no early publication).
  std::function<void()> published_before_ba;
  // Null without a vocabulary.
  std::unique_ptr<PlaceRecognitionWorker> places;
  // options.place_recognition_in_thread: what Process() sends to the worker
  // once it has published the keyframe's map (or the new map).
  struct QueuedRecognition {
    map_t map_id = kInvalidMapId;
    frame_t keyframe_id = kInvalidFrameId;  // kInvalidFrameId: index only.
    std::vector<frame_t> index;             // A new map's keyframes.
    bool merge = false;                     // Look for merges too.
  };
  std::optional<QueuedRecognition> queued_recognition;
  std::optional<MergeChange> merge_change;
  // options.global_ba_in_thread: the global BA's thread. One job at a time:
  // a later loop or merge, in this map or another, stops the running one (as
  // ORB-SLAM's single global BA thread), the newest correction being the one
  // to refine. Start() waits for the stopped job's solver iteration to end.
  BackgroundTask<GlobalBaOutcome> global_ba;
  // Set by StopLocalBundleAdjustment (any thread), cleared per keyframe.
  std::atomic<bool> stop_ba{false};

  // Guards the published snapshot (written by Process, read by Snapshot).
  mutable Mutex snapshot_mutex;
  MapSnapshot snapshot GUARDED_BY(snapshot_mutex);
  std::map<map_t, MapSnapshot> other_snapshots GUARDED_BY(snapshot_mutex);
};

void LocalMapper::Impl::Publish() {
  const MapEntry* active = atlas.active();
  MapSnapshot copy =
      active ? std::make_shared<const Map>(active->map) : MapSnapshot();
  MutexLock lock(&snapshot_mutex);
  snapshot = std::move(copy);
}

void LocalMapper::Impl::PublishOthers(map_t changed) {
  std::map<map_t, MapSnapshot> before;
  {
    MutexLock lock(&snapshot_mutex);
    before = other_snapshots;
  }
  std::map<map_t, MapSnapshot> after;
  for (map_t id : atlas.MapIds()) {
    if (id == atlas.active_map_id()) continue;
    auto it = before.find(id);
    after[id] = it != before.end() && id != changed
                    ? it->second
                    : std::make_shared<const Map>(atlas.entry(id).map);
  }
  MutexLock lock(&snapshot_mutex);
  other_snapshots = std::move(after);
}

void LocalMapper::Impl::ActivateForTracker(map_t map_id) {
  Sim3d unused;
  const map_t live = LiveMap(map_id, &unused);
  if (live != atlas.active_map_id()) atlas.Activate(live);
}

MapDelta LocalMapper::Impl::ProcessInitialMap(InitialMapProposal proposal) {
  MapEntry& entry = atlas.AddMap(std::move(proposal.map));
  report.map_id = entry.map.id();
  MapEditor editor(&entry.map, context.scale_factors);
  editor.MarkAllAsNew();
  std::vector<point3d_t> point_ids;
  for (const auto& [pid, p] : entry.map.points()) point_ids.push_back(pid);
  std::sort(point_ids.begin(), point_ids.end());
  for (point3d_t pid : point_ids) {
    if (entry.map.point(pid).observations.empty()) {
      editor.ErasePoint(pid);
      continue;
    }
    editor.UpdateDescriptor(pid);
    editor.UpdateNormalAndDepth(pid);
  }
  if (places != nullptr) {
    if (options.place_recognition_in_thread) {
      queued_recognition = QueuedRecognition{entry.map.id(), kInvalidFrameId,
                                             entry.map.KeyframeIds(), false};
    } else {
      places->Index(Unowned(entry.map), entry.map.KeyframeIds());
    }
  }
  return editor.Finish();
}

void LocalMapper::Impl::ResolvePointIds(const MapEntry& entry,
                                        Keyframe* keyframe) {
  std::unordered_set<point3d_t> used;
  for (point3d_t& pid : keyframe->point_ids) {
    if (pid == kInvalidPoint3dId) continue;
    const point3d_t live = entry.Resolve(pid);
    if (live == kInvalidPoint3dId || !used.insert(live).second) {
      pid = kInvalidPoint3dId;
      ++report.num_dropped_point_ids;
    } else {
      pid = live;
      ++report.num_keyframe_observations;
    }
  }
}

MapDelta LocalMapper::Impl::ProcessKeyframe(KeyframeProposal proposal) {
  // A stop asked for while an earlier proposal ran is stale.
  stop_ba.store(false, std::memory_order_relaxed);
  Sim3d live_from_proposed;
  proposal.map_id = LiveMap(proposal.map_id, &live_from_proposed);
  proposal.keyframe.cam_from_world =
      MovePose(proposal.keyframe.cam_from_world, live_from_proposed);
  MapEntry& entry = atlas.entry(proposal.map_id);
  Map& map = entry.map;
  const frame_t kf_id = proposal.keyframe.frame_id;
  report.map_id = proposal.map_id;
  report.keyframe_id = kf_id;
  MapEditor editor(&map, context.scale_factors);
  const int min_obs = options.min_observations_after_erase;

  // 1. Insert the keyframe.
  Timer timer;
  ResolvePointIds(entry, &proposal.keyframe);
  editor.AddKeyframe(std::move(proposal.keyframe));
  const int64_t index = ++entry.num_keyframes_inserted;
  {
    std::unordered_set<point3d_t> seen;
    for (point3d_t pid : map.keyframe(kf_id).point_ids) {
      if (pid == kInvalidPoint3dId || !seen.insert(pid).second) continue;
      editor.UpdateNormalAndDepth(pid);
      editor.UpdateDescriptor(pid);
    }
  }
  report.insert_ms = timer.ElapsedMs();

  // 2. Recent point culling.
  timer.Restart();
  if (options.cull_points) {
    report.num_culled_recent_points = static_cast<int>(
        CullRecentPoints(index, options.point_culling, &entry.recent_points,
                         &editor)
            .size());
  }
  report.point_culling_ms = timer.ElapsedMs();

  // 3. New points.
  timer.Restart();
  if (options.create_points) {
    const std::vector<point3d_t> created = CreateNewMapPoints(
        kf_id, context, options.point_creation, ids, &editor);
    for (point3d_t pid : created) entry.recent_points.push_back({pid, index});
    report.num_created_points = static_cast<int>(created.size());
  }
  report.creation_ms = timer.ElapsedMs();

  // 4. Fusion of duplicates.
  timer.Restart();
  if (options.fuse_points) {
    report.num_fusions = SearchInNeighbors(kf_id, context, options.fusion,
                                           &entry.grids, &editor);
  }
  report.fusion_ms = timer.ElapsedMs();

  // 5. Local bundle adjustment.
  if (published_before_ba && proposal.map_id == atlas.active_map_id()) {
    timer.Restart();
    Publish();
    report.snapshot_ms += timer.ElapsedMs();
    published_before_ba();
  }
  timer.Restart();
  if (options.run_local_ba &&
      static_cast<int>(map.NumKeyframes()) >=
          options.min_keyframes_for_local_ba) {
    LocalBundleAdjustmentOptions local_ba = options.local_ba;
    local_ba.ba.stop = &stop_ba;
    report.local_ba = LocalBundleAdjust(kf_id, entry.first_keyframe, context,
                                        local_ba, min_obs, &editor);
  } else {
    report.local_ba.skipped_reason = "disabled or too few keyframes";
  }
  report.local_ba_ms = timer.ElapsedMs();

  // 6. Redundant keyframes.
  timer.Restart();
  if (options.cull_keyframes) {
    const std::vector<frame_t> culled = CullRedundantKeyframes(
        kf_id, entry.first_keyframe, context, options.keyframe_culling,
        min_obs, &editor);
    report.num_culled_keyframes = static_cast<int>(culled.size());
  }
  for (frame_t id : editor.erased_keyframes()) entry.grids.Erase(id);
  report.keyframe_culling_ms = timer.ElapsedMs();

  // 7. Places: another map, or a loop.
  timer.Restart();
  RecognizePlace(entry, kf_id, &editor);
  report.loop_detection_ms = timer.ElapsedMs();

  for (const auto& [from, into] : editor.merges()) {
    entry.replaced_by[from] = into;
  }
  MapDelta delta = editor.Finish();
  if (report.merge && options.merge_maps) MergeActiveMap(proposal.map_id, kf_id);
  return delta;
}

map_t LocalMapper::Impl::LiveMap(map_t map_id, Sim3d* live_from_proposed) const {
  const map_t live = atlas.Survivor(map_id);
  THROW_CHECK_MSG(live != kInvalidMapId, "no map " << map_id);
  *live_from_proposed = Sim3d();
  if (live != map_id) {
    const MergedMap* merged = atlas.entry(live).map.FindMergedMap(map_id);
    THROW_CHECK(merged != nullptr);
    *live_from_proposed = merged->this_from_merged;
  }
  return live;
}

void LocalMapper::Impl::RecognizePlace(MapEntry& entry, frame_t kf_id, MapEditor* editor) {
  if (places == nullptr) return;
  places->Erase(editor->erased_keyframes());
  if (!entry.map.HasKeyframe(kf_id)) return;
  // Merges only from the active map (a recovered keyframe of an older map
  // is indexed and checked for loops).
  const bool merge = options.merge_maps && entry.map.id() == atlas.active_map_id();
  if (options.place_recognition_in_thread) {
    queued_recognition = QueuedRecognition{entry.map.id(), kf_id, {}, merge};
    return;
  }
  std::vector<MapSnapshot> others;
  if (merge) {
    for (map_t id : atlas.MapIds()) {
      if (id != entry.map.id()) others.push_back(Unowned(atlas.entry(id).map));
    }
  }
  std::optional<Recognition> r = places->Recognize(Unowned(entry.map), kf_id, std::move(others));
  report.loop_stats = r->stats;
  ApplyRecognition(entry, kf_id, std::move(r->found), editor);
}

void LocalMapper::Impl::SendQueuedRecognition() {
  if (!queued_recognition) return;
  const QueuedRecognition q = std::move(*queued_recognition);
  queued_recognition.reset();
  MapSnapshot map;
  std::vector<MapSnapshot> others;
  {
    MutexLock lock(&snapshot_mutex);
    if (snapshot != nullptr && snapshot->id() == q.map_id) {
      map = snapshot;
    } else if (auto it = other_snapshots.find(q.map_id); it != other_snapshots.end()) {
      map = it->second;
    }
    if (q.merge) {
      for (const auto& [id, other] : other_snapshots) {
        if (id != q.map_id) others.push_back(other);
      }
    }
  }
  THROW_CHECK_MSG(map != nullptr, "map " << q.map_id << " was not published");
  if (!q.index.empty()) places->Index(map, q.index);
  if (q.keyframe_id != kInvalidFrameId) {
    places->Recognize(std::move(map), q.keyframe_id, std::move(others));
  }
}

void LocalMapper::Impl::ApplyRecognition(MapEntry& entry, frame_t kf_id,
                                         PlaceRecognitionResult found, MapEditor* editor) {
  report.merge = std::move(found.merge);
  report.loop = std::move(found.loop);
  if (report.loop && options.correct_loops) {
    editor->BeginCorrection();
    report.loop_correction = CorrectLoop(*report.loop, options.loop_correction, editor);
    if (report.loop_correction.corrected && options.fuse_points) {
      report.num_fusions +=
          SearchInNeighbors(kf_id, context, options.fusion, &entry.grids, editor);
    }
    if (report.loop_correction.corrected) AdjustWholeMap(entry, editor);
  }
}

namespace {

// Point pairs of a recognition made on snapshots, followed to the live
// points (`first` in `a`, `second` in `b`); pairs with a culled point dropped.
void ResolvePointMatches(const MapEntry& a, const MapEntry& b, DetectedLoop* match) {
  std::vector<std::pair<point3d_t, point3d_t>> live;
  for (const auto& [p, q] : match->point_matches) {
    const point3d_t lp = a.Resolve(p), lq = b.Resolve(q);
    if (lp != kInvalidPoint3dId && lq != kInvalidPoint3dId) live.emplace_back(lp, lq);
  }
  match->point_matches = std::move(live);
}

}  // namespace

bool LocalMapper::Impl::ApplyThreadRecognition(Recognition r, MapDelta* delta) {
  report.map_id = r.map_id;
  report.keyframe_id = r.keyframe_id;
  report.loop_stats = r.stats;
  report.loop_detection_ms = r.ms;
  // The keyframe's map may have been merged into another since.
  if (!atlas.HasMap(r.map_id)) return false;
  MapEntry& entry = atlas.entry(r.map_id);
  if (!entry.map.HasKeyframe(r.keyframe_id)) return false;
  if (r.found.merge) {
    DetectedMerge& merge = *r.found.merge;
    if (!options.merge_maps || r.map_id != atlas.active_map_id() ||
        merge.into_map_id == r.map_id || !atlas.HasMap(merge.into_map_id) ||
        !atlas.entry(merge.into_map_id).map.HasKeyframe(merge.match.loop_keyframe_id)) {
      return false;
    }
    ResolvePointMatches(entry, atlas.entry(merge.into_map_id), &merge.match);
    report.merge = std::move(merge);
    MergeActiveMap(r.map_id, r.keyframe_id);
    return true;
  }
  if (!r.found.loop) return true;
  if (!entry.map.HasKeyframe(r.found.loop->loop_keyframe_id)) return false;
  ResolvePointMatches(entry, entry, &*r.found.loop);
  MapEditor editor(&entry.map, context.scale_factors);
  ApplyRecognition(entry, r.keyframe_id, std::move(r.found), &editor);
  for (const auto& [from, into] : editor.merges()) entry.replaced_by[from] = into;
  places->Erase(editor.erased_keyframes());
  *delta = editor.Finish();
  return true;
}

void LocalMapper::Impl::AdjustWholeMap(const MapEntry& entry, MapEditor* editor) {
  if (!options.global_ba) return;
  if (options.global_ba_in_thread) {
    global_ba.Start([job = MakeGlobalBaJob(entry.map, entry.first_keyframe),
                     context = context, ba = options.global_ba_options](
                        const std::atomic<bool>& stop) mutable {
      return RunGlobalBaJob(std::move(job), context, ba, stop);
    });
    return;
  }
  const Timer timer;
  BundleAdjustmentOptions ba = options.global_ba_options;
  ba.stop = &stop_ba;
  report.global_ba = GlobalBundleAdjust(entry.first_keyframe, context, ba,
                                        options.min_observations_after_erase, editor);
  report.global_ba_ms = timer.ElapsedMs();
}

namespace {

// Both maps' recently triangulated points stay watched by point culling,
// each as old (in keyframes inserted since) as it was; the survivor's
// counter goes on from both maps' keyframes.
void MergeRecentPoints(MapEntry* from, MapEntry* into) {
  const int64_t n_from = from->num_keyframes_inserted, n_into = into->num_keyframes_inserted;
  std::vector<RecentPoint> merged;
  for (RecentPoint p : into->recent_points) {
    p.created_index += n_from;
    merged.push_back(p);
  }
  for (RecentPoint p : from->recent_points) {
    p.created_index += n_into;
    merged.push_back(p);
  }
  std::stable_sort(merged.begin(), merged.end(), [](const RecentPoint& a, const RecentPoint& b) {
    return a.created_index < b.created_index;
  });
  into->recent_points = std::move(merged);
  into->num_keyframes_inserted = n_into + n_from;
}

}  // namespace

void LocalMapper::Impl::FollowWeldingWindow(
    const std::unordered_map<frame_t, Rigid3d>& before, MapEditor* editor) {
  // The merged map's keyframes the welding BA left where they were move.
  std::vector<frame_t> free_ids;
  bool welded = false;
  for (const auto& [id, pose] : before) {
    if (!editor->map().HasKeyframe(id)) continue;
    const Rigid3d& now = editor->map().keyframe(id).cam_from_world;
    const bool same = now.rotation.coeffs() == pose.rotation.coeffs() &&
                      now.translation == pose.translation;
    if (same) {
      free_ids.push_back(id);
    } else {
      welded = true;
    }
  }
  if (!welded) return;
  std::sort(free_ids.begin(), free_ids.end());
  report.weld_pose_graph =
      slamdb::FollowWeldingWindow(before, free_ids, options.loop_correction, editor);
}

void LocalMapper::Impl::MergeActiveMap(map_t from_id, frame_t kf_id) {
  const DetectedMerge& merge = *report.merge;
  MapEntry& from = atlas.entry(from_id);
  MapEntry& into = atlas.entry(merge.into_map_id);
  MapEditor editor(&into.map, context.scale_factors);
  report.map_merge = MergeMaps(merge, from.map, options.map_merge, &editor);
  if (!report.map_merge.merged) return;
  // The welding window: duplicates around the keyframe, then its local BA
  // (the older map's gauge keyframe stays fixed).
  if (options.fuse_points) {
    report.num_fusions += SearchInNeighbors(kf_id, context, options.fusion, &into.grids, &editor);
  }
  if (options.run_local_ba) {
    std::unordered_map<frame_t, Rigid3d> before;
    for (frame_t id : from.map.KeyframeIds()) {
      if (into.map.HasKeyframe(id)) before[id] = into.map.keyframe(id).cam_from_world;
    }
    LocalBundleAdjust(kf_id, into.first_keyframe, context, options.local_ba,
                      options.min_observations_after_erase, &editor);
    if (options.map_merge.follow_welding_window) FollowWeldingWindow(before, &editor);
  }
  AdjustWholeMap(into, &editor);
  for (frame_t id : editor.erased_keyframes()) into.grids.Erase(id);
  places->Erase(editor.erased_keyframes());
  // Whoever holds a pose or a point id of the merged map finds it here.
  into.replaced_by.insert(from.replaced_by.begin(), from.replaced_by.end());
  for (const auto& [a, b] : editor.merges()) into.replaced_by[a] = b;
  for (const MergedMap& m : from.map.merged_maps()) {
    into.map.AddMergedMap({m.map_id, m.frame_id, merge.into_from_from * m.this_from_merged});
  }
  into.map.AddMergedMap({from_id, kf_id, merge.into_from_from});
  MergeRecentPoints(&from, &into);

  MergeChange change;
  change.record = {from_id, merge.into_map_id, kf_id, merge.match.loop_keyframe_id,
                   merge.into_from_from, merge.match.num_inliers};
  change.delta = editor.Finish();
  change.delta.map_id = merge.into_map_id;
  merge_change = std::move(change);
  report.merged_map_id = from_id;
  report.map_id = merge.into_map_id;
  places->MapMerged(from_id, merge.into_map_id);
  atlas.RetireMerged(from_id, merge.into_map_id);
}

MapDelta LocalMapper::Impl::ProcessPointStats(
    const PointStatsProposal& proposal) {
  Sim3d unused;
  MapEntry& entry = atlas.entry(LiveMap(proposal.map_id, &unused));
  report.map_id = entry.map.id();
  for (point3d_t pid : proposal.visible) {
    const point3d_t live = entry.Resolve(pid);
    if (live != kInvalidPoint3dId) ++entry.map.point(live).visible;
  }
  for (point3d_t pid : proposal.found) {
    const point3d_t live = entry.Resolve(pid);
    if (live != kInvalidPoint3dId) ++entry.map.point(live).found;
  }
  MapDelta delta;
  delta.map_id = proposal.map_id;
  return delta;
}

LocalMapper::LocalMapper(const LocalMapperOptions& options,
                         const Camera& camera,
                         const std::vector<double>& scale_factors,
                         IdSource* ids) {
  THROW_CHECK(options.Check());
  THROW_CHECK(ids != nullptr);
  impl_ = std::make_unique<Impl>(options, camera, scale_factors, ids);
}

LocalMapper::~LocalMapper() = default;

void LocalMapper::PublishBeforeLocalBundleAdjustment(std::function<void()> published) {
  impl_->published_before_ba = std::move(published);
}

void LocalMapper::StopLocalBundleAdjustment() {
  impl_->stop_ba.store(true, std::memory_order_relaxed);
}

MapDelta LocalMapper::Process(MapProposal proposal) {
  Impl& impl = *impl_;
  impl.report = LocalMappingReport();
  impl.merge_change.reset();
  Timer total;
  MapDelta delta;
  bool publish = false;
  const map_t active_before = impl.atlas.active_map_id();
  if (auto* kf = std::get_if<KeyframeProposal>(&proposal)) {
    if (!kf->keyframe.from_recovery) impl.ActivateForTracker(kf->map_id);
  } else if (auto* stats = std::get_if<PointStatsProposal>(&proposal)) {
    impl.ActivateForTracker(stats->map_id);
  }
  if (auto* init = std::get_if<InitialMapProposal>(&proposal)) {
    delta = impl.ProcessInitialMap(std::move(*init));
    publish = true;
  } else if (auto* kf = std::get_if<KeyframeProposal>(&proposal)) {
    delta = impl.ProcessKeyframe(std::move(*kf));
    publish = impl.report.map_id == impl.atlas.active_map_id();
  } else {
    const auto& stats = std::get<PointStatsProposal>(proposal);
    delta = impl.ProcessPointStats(stats);
    publish = impl.options.publish_after_point_stats &&
              impl.report.map_id == impl.atlas.active_map_id();
  }
  const map_t active = impl.atlas.active_map_id();
  if (active != active_before) publish = true;
  if (active != active_before || impl.report.map_id != active) {
    impl.PublishOthers(impl.report.map_id);
  }
  if (publish) {
    Timer timer;
    impl.Publish();
    impl.report.snapshot_ms += timer.ElapsedMs();
  }
  impl.SendQueuedRecognition();
  impl.report.total_ms = total.ElapsedMs();
  return delta;
}

std::vector<LocalMapper::PlaceChange> LocalMapper::TakePlaceRecognitions(bool wait) {
  Impl& impl = *impl_;
  std::vector<PlaceChange> changes;
  if (impl.places == nullptr) return changes;
  for (Recognition& r : impl.places->Take(wait)) {
    impl.report = LocalMappingReport();
    impl.merge_change.reset();
    PlaceChange change;
    const map_t active_before = impl.atlas.active_map_id();
    const map_t map_id = r.map_id;
    change.applied = impl.ApplyThreadRecognition(std::move(r), &change.delta);
    change.report = impl.report;
    change.merge = std::move(impl.merge_change);
    impl.merge_change.reset();
    if (change.merge || !change.delta.empty()) {
      if (impl.atlas.active_map_id() != active_before || change.merge ||
          map_id == impl.atlas.active_map_id()) {
        impl.Publish();
      }
      impl.PublishOthers(change.merge ? change.merge->record.into_map_id : map_id);
    }
    changes.push_back(std::move(change));
  }
  return changes;
}

std::optional<LocalMapper::GlobalBaChange> LocalMapper::TakeGlobalBundleAdjustment(bool wait) {
  Impl& impl = *impl_;
  std::optional<GlobalBaOutcome> outcome = impl.global_ba.Take(wait);
  if (!outcome || !impl.atlas.HasMap(outcome->job.map_id)) return std::nullopt;
  const map_t map_id = outcome->job.map_id;
  MapEditor editor(&impl.atlas.entry(map_id).map, impl.context.scale_factors);
  editor.BeginCorrection();
  GlobalBaChange change;
  change.summary = ApplyGlobalBa(*outcome, impl.context,
                                 impl.options.min_observations_after_erase, &editor);
  change.ms = outcome->ms;
  change.delta = editor.Finish();
  if (!change.summary.ran) return change;  // Nothing applied: the snapshots hold.
  if (map_id == impl.atlas.active_map_id()) {
    impl.Publish();
  } else {
    impl.PublishOthers(map_id);
  }
  return change;
}

std::optional<LocalMapper::MergeChange> LocalMapper::TakeMerge() {
  std::optional<MergeChange> change = std::move(impl_->merge_change);
  impl_->merge_change.reset();
  return change;
}

LocalMapper::AtlasSnapshots LocalMapper::Snapshots() const {
  MutexLock lock(&impl_->snapshot_mutex);
  AtlasSnapshots maps;
  maps.active = impl_->snapshot;
  for (const auto& [id, map] : impl_->other_snapshots) maps.others.push_back(map);
  return maps;
}

MapSnapshot LocalMapper::Snapshot() const {
  MutexLock lock(&impl_->snapshot_mutex);
  return impl_->snapshot;
}

const LocalMappingReport& LocalMapper::LastReport() const {
  return impl_->report;
}

std::vector<map_t> LocalMapper::MapIds() const { return impl_->atlas.MapIds(); }

map_t LocalMapper::ActiveMapId() const { return impl_->atlas.active_map_id(); }

const Map& LocalMapper::map(map_t map_id) const {
  return impl_->atlas.entry(map_id).map;
}

}  // namespace slamdb
