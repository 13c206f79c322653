// The map owner: applies every proposal to the atlas of maps (the initial map,
// new keyframes from the tracker, point statistics) and does ORB-SLAM's local
// mapping for each new keyframe: point culling, new points by triangulation
// with covisible keyframes, duplicate fusion, local bundle adjustment
// (Ceres), redundant keyframe culling. Publishes an immutable snapshot of the
// active map after each change and reports each change as a MapDelta for the
// database.
//
// Per KeyframeProposal, in ORB-SLAM's order:
//   1. insert the keyframe: its point_ids become observations (ids of points
//      merged since the proposer's snapshot are followed to the survivor;
//      culled ones are dropped), then refresh those points' descriptor,
//      normal and depth range;
//   2. MapPointCulling of the recently triangulated points;
//   3. CreateNewMapPoints with the best covisible keyframes;
//   4. SearchInNeighbors (fusion of duplicates);
//   5. LocalBundleAdjustment (when the map has min_keyframes_for_local_ba);
//   6. KeyFrameCulling;
//   7. place recognition (loop_detection.h), when a vocabulary is given
//      (inline, or in its own thread: place_recognition_in_thread):
//      the keyframe is indexed; a keyframe of the active map recognized in
//      another map merges the active map into that one (merge_maps,
//      map_merge.h: duplicates fused around the keyframe, then a local BA
//      of the welding window), else a loop it closes is reported, and
//      corrected with correct_loops (loop_correction.h).
// After a merge, proposals naming the merged map (made from older
// snapshots, or by recovery) are applied to the map it went into, their
// poses moved by the merge's Sim(3).
// A proposal for a map other than the active one is applied to that map the
// same way. One from the tracker (a point-stats proposal, or a keyframe not
// from recovery) makes that map the active one first: the tracker has
// relocalized in it. The active map is published by Snapshot(), the others
// with it by Snapshots() (republished when they change).
//
// Thread safety: Process() from one thread (the owner); Snapshot() from any.
// Deterministic for a fixed sequence of proposals.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "geometry/camera.h"
#include "mapping/culling.h"
#include "mapping/fusion.h"
#include "mapping/local_ba.h"
#include "mapping/loop_correction.h"
#include "mapping/loop_detection.h"
#include "mapping/map_merge.h"
#include "mapping/point_creation.h"
#include "scene/map_proposal.h"

namespace slamdb {

struct LocalMapperOptions {
  // Covisibility graph edges: keyframes sharing at least this many points
  // (ORB-SLAM: 15).
  int min_covisibility_weight = 15;
  // A point losing an observation (local BA outlier, culled keyframe) is
  // erased when fewer than this many remain (ORB-SLAM: <= 2 -> culled).
  int min_observations_after_erase = 3;
  // Local BA runs once the map has at least this many keyframes (ORB-SLAM:
  // more than 2).
  int min_keyframes_for_local_ba = 3;
  PointCullingOptions point_culling;
  PointCreationOptions point_creation;
  FusionOptions fusion;
  LocalBundleAdjustmentOptions local_ba;
  KeyframeCullingOptions keyframe_culling;
  // Switches for the steps of a keyframe (all on in ORB-SLAM).
  bool cull_points = true;
  bool create_points = true;
  bool fuse_points = true;
  bool run_local_ba = true;
  bool cull_keyframes = true;
  // Publish a new snapshot after a PointStatsProposal too. Off by default:
  // visible/found only matter to the mapper's own culling, and copying the
  // map after every tracked frame would cost time growing with the map; the
  // counters reach the snapshot with the next keyframe.
  bool publish_after_point_stats = false;
  // Loop detection after each keyframe; null vocabulary: none.
  std::shared_ptr<const Vocabulary> vocabulary;
  LoopDetectionOptions loop_detection;
  // Where loop and merge detection run (place_recognition_worker.h). false
  // (--sequential): inline, step 7 of each keyframe. true (threaded runs):
  // in their own thread, on the snapshots published after the keyframe;
  // TakePlaceRecognitions applies what they found (correction, merge).
  bool place_recognition_in_thread = false;
  // A detected loop is corrected (loop_correction.h), then the keyframe's
  // duplicates are fused again with its new neighbours.
  bool correct_loops = true;
  LoopCorrectionOptions loop_correction;
  // A keyframe of the active map recognized in another map of the atlas
  // merges the two (needs the vocabulary).
  bool merge_maps = true;
  MapMergeOptions map_merge;
  // After a corrected loop or a merge, a bundle adjustment of the whole map
  // (ORB-SLAM: 10 iterations, robust, in its own thread).
  bool global_ba = true;
  // Where it runs. false (--sequential): inline, in Process(), stopped like
  // local BA by StopLocalBundleAdjustment. true (threaded runs): in its own
  // thread (global_ba.h), which a later loop or merge stops and restarts;
  // TakeGlobalBundleAdjustment applies its result.
  bool global_ba_in_thread = false;
  BundleAdjustmentOptions global_ba_options = [] {
    BundleAdjustmentOptions o;
    o.max_iterations = 10;
    return o;
  }();

  bool Check() const;
};

// What the last Process() did, for logs and benchmarks.
struct LocalMappingReport {
  map_t map_id = kInvalidMapId;
  frame_t keyframe_id = kInvalidFrameId;  // kInvalidFrameId: not a keyframe.
  int num_keyframe_observations = 0;  // Point ids of the proposal applied.
  int num_dropped_point_ids = 0;      // Culled since the proposer's snapshot.
  int num_culled_recent_points = 0;
  int num_created_points = 0;
  int num_fusions = 0;
  LocalBundleAdjustmentSummary local_ba;
  int num_culled_keyframes = 0;
  LoopDetectionStats loop_stats;
  std::optional<DetectedLoop> loop;  // A loop the keyframe closes.
  LoopCorrectionReport loop_correction;
  // Another map the keyframe was recognized in, and the merge, if made
  // (then map_id is the map that survived).
  std::optional<DetectedMerge> merge;
  MapMergeReport map_merge;
  LoopCorrectionReport weld_pose_graph;  // After the welding BA.
  map_t merged_map_id = kInvalidMapId;
  // After a loop or a merge, when run inline (else TakeGlobalBundleAdjustment).
  LocalBundleAdjustmentSummary global_ba;
  double global_ba_ms = 0;
  double insert_ms = 0, point_culling_ms = 0, creation_ms = 0, fusion_ms = 0,
         local_ba_ms = 0, keyframe_culling_ms = 0, loop_detection_ms = 0,
         snapshot_ms = 0, total_ms = 0;
};

class LocalMapper {
 public:
  // `camera` gives K and the image bounds (keypoints are undistorted);
  // `scale_factors` are the ORB pyramid's (scale_factor^l); `ids` must
  // outlive the mapper. Throws CheckError if !options.Check().
  LocalMapper(const LocalMapperOptions& options, const Camera& camera,
              const std::vector<double>& scale_factors, IdSource* ids);
  ~LocalMapper();

  // Applies one proposal and returns what changed. An InitialMapProposal's
  // map (id not in the atlas yet) becomes the active map and its delta lists
  // all its points, observations, keyframes and poses. A KeyframeProposal or
  // PointStatsProposal must name a map in the atlas (CheckError otherwise).
  MapDelta Process(MapProposal proposal);

  // A merge made by the last Process(): its record and the surviving map's
  // delta, which the database applies after Process()'s own delta (that one
  // still names the merged map). Taken once.
  struct MergeChange {
    MapMergeRecord record;
    MapDelta delta;
  };
  std::optional<MergeChange> TakeMerge();

  // options.place_recognition_in_thread: what the place recognition thread
  // found since the last call (with `wait`: for every keyframe sent so far),
  // in keyframe order, each applied to the live maps as Process() would
  // have: a loop corrected (delta, with its global BA started as set), a
  // merge made (merge). A recognition whose keyframes, maps or active map
  // are gone since is dropped (applied false). report holds what a
  // Process() report holds of place recognition. Same thread rules as
  // TakeGlobalBundleAdjustment; the database applies delta, then merge.
  struct PlaceChange {
    bool applied = false;
    LocalMappingReport report;
    MapDelta delta;
    std::optional<MergeChange> merge;
  };
  std::vector<PlaceChange> TakePlaceRecognitions(bool wait);

  // options.global_ba_in_thread: the global BA that has finished since the
  // last call (with `wait`: the running one, once it has), applied to its
  // map (GlobalBaChange::delta, a correction that frames follow), which is
  // published again. Nothing when none is pending, and when its map was
  // merged into another since. Not thread-safe: from the thread that runs
  // Process(), between two of them, or from the owner once no Process() runs
  // (at the end of a run). The database applies the delta before the next
  // Process()'s.
  struct GlobalBaChange {
    MapDelta delta;
    LocalBundleAdjustmentSummary summary;
    double ms = 0;  // The adjustment's time in its thread.
  };
  std::optional<GlobalBaChange> TakeGlobalBundleAdjustment(bool wait);

  // Thread-safe (ORB-SLAM's InterruptBA): the local bundle adjustment of the
  // keyframe being processed stops after its current iteration, so a
  // tracker that needs a keyframe finds local mapping idle sooner. No effect
  // on later keyframes.
  void StopLocalBundleAdjustment();

  // Before its local bundle adjustment, a keyframe of the active map is
  // published once more (Snapshot() then holds its new and fused points) and
  // `published` is called, in the thread that runs Process(). For a tracker
  // that waits for the keyframe's points but not for the adjustment. Call
  // before the first Process().
  void PublishBeforeLocalBundleAdjustment(std::function<void()> published);

  // The active map as of the last Process() (null before the first map):
  // an immutable copy whose keyframes share their features with the live
  // map. See LocalMapperOptions::publish_after_point_stats.
  MapSnapshot Snapshot() const;
  // The active map (as Snapshot()) and the other maps of the atlas as of the
  // last Process(), by id ascending (for relocalization in every map), under
  // one lock: the pair a tracker sees is one state of the atlas, also when a
  // Process() in between activates another map.
  struct AtlasSnapshots {
    MapSnapshot active;
    std::vector<MapSnapshot> others;
  };
  AtlasSnapshots Snapshots() const;

  // The owner thread's view (not thread-safe): the report of the last
  // Process(), the maps in the atlas (ascending) and the active map id.
  const LocalMappingReport& LastReport() const;
  std::vector<map_t> MapIds() const;
  map_t ActiveMapId() const;
  // A map of the atlas (owner thread only; CheckError for unknown ids).
  const Map& map(map_t map_id) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace slamdb
