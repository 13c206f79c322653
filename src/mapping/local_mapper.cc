#include "mapping/local_mapper.h"

#include <algorithm>
#include <atomic>
#include <unordered_set>
#include <utility>

#include "mapping/atlas.h"
#include "mapping/map_editor.h"
#include "mapping/mapping_context.h"
#include "util/check.h"
#include "util/timer.h"

namespace slamdb {

bool LocalMapperOptions::Check() const {
  return min_covisibility_weight >= 1 && min_observations_after_erase >= 1 &&
         min_keyframes_for_local_ba >= 2 && point_culling.Check() &&
         point_creation.Check() && fusion.Check() && local_ba.Check() &&
         keyframe_culling.Check() && loop_detection.Check() && loop_correction.Check() &&
         (vocabulary == nullptr || !vocabulary->empty());
}

struct LocalMapper::Impl {
  Impl(const LocalMapperOptions& o, const Camera& camera,
       const std::vector<double>& scale_factors, IdSource* id_source)
      : options(o),
        context(MappingContext::Create(camera, scale_factors,
                                       o.min_covisibility_weight)),
        ids(id_source) {
    if (o.vocabulary != nullptr) {
      loops = std::make_unique<LoopDetector>(o.loop_detection, o.vocabulary, context);
    }
  }

  MapDelta ProcessInitialMap(InitialMapProposal proposal);
  MapDelta ProcessKeyframe(KeyframeProposal proposal);
  MapDelta ProcessPointStats(const PointStatsProposal& proposal);
  // Replaces the proposal's point ids by the live points they stand for.
  void ResolvePointIds(const MapEntry& entry, Keyframe* keyframe);
  // Copies the active map into a new snapshot.
  void Publish();

  const LocalMapperOptions options;
  const MappingContext context;
  IdSource* const ids;
  Atlas atlas;
  LocalMappingReport report;

  // See PublishBeforeLocalBundleAdjustment (empty: no early publication).
  std::function<void()> published_before_ba;
  // Null without a vocabulary.
  std::unique_ptr<LoopDetector> loops;
  // Set by StopLocalBundleAdjustment (any thread), cleared per keyframe.
  std::atomic<bool> stop_ba{false};

  // Guards the published snapshot (written by Process, read by Snapshot).
  mutable std::mutex snapshot_mutex;
  MapSnapshot snapshot;  // GUARDED_BY(snapshot_mutex)
};

void LocalMapper::Impl::Publish() {
  const MapEntry* active = atlas.active();
  MapSnapshot copy =
      active ? std::make_shared<const Map>(active->map) : MapSnapshot();
  std::lock_guard<std::mutex> lock(snapshot_mutex);
  snapshot = std::move(copy);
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
  if (loops != nullptr) {
    for (frame_t id : entry.map.KeyframeIds()) loops->Process(entry.map, id);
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

  // 7. Loops.
  timer.Restart();
  if (loops != nullptr) {
    for (frame_t id : editor.erased_keyframes()) loops->Erase(id);
    if (entry.map.HasKeyframe(kf_id)) {
      report.loop = loops->Process(entry.map, kf_id, &report.loop_stats);
    }
    if (report.loop && options.correct_loops) {
      report.loop_correction = CorrectLoop(*report.loop, options.loop_correction, &editor);
      if (report.loop_correction.corrected && options.fuse_points) {
        report.num_fusions +=
            SearchInNeighbors(kf_id, context, options.fusion, &entry.grids, &editor);
      }
    }
  }
  report.loop_detection_ms = timer.ElapsedMs();

  for (const auto& [from, into] : editor.merges()) {
    entry.replaced_by[from] = into;
  }
  return editor.Finish();
}

MapDelta LocalMapper::Impl::ProcessPointStats(
    const PointStatsProposal& proposal) {
  MapEntry& entry = atlas.entry(proposal.map_id);
  report.map_id = proposal.map_id;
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
  Timer total;
  MapDelta delta;
  bool publish = false;
  if (auto* init = std::get_if<InitialMapProposal>(&proposal)) {
    delta = impl.ProcessInitialMap(std::move(*init));
    publish = true;
  } else if (auto* kf = std::get_if<KeyframeProposal>(&proposal)) {
    const map_t map_id = kf->map_id;
    delta = impl.ProcessKeyframe(std::move(*kf));
    publish = map_id == impl.atlas.active_map_id();
  } else {
    const auto& stats = std::get<PointStatsProposal>(proposal);
    delta = impl.ProcessPointStats(stats);
    publish = impl.options.publish_after_point_stats &&
              stats.map_id == impl.atlas.active_map_id();
  }
  if (publish) {
    Timer timer;
    impl.Publish();
    impl.report.snapshot_ms += timer.ElapsedMs();
  }
  impl.report.total_ms = total.ElapsedMs();
  return delta;
}

MapSnapshot LocalMapper::Snapshot() const {
  std::lock_guard<std::mutex> lock(impl_->snapshot_mutex);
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
