#include "tracking/tracker.h"

#include <algorithm>
#include <map>
#include <sstream>
#include <string>
#include <utility>

#include "tracking/tracked_frame.h"
#include "util/check.h"
#include "util/timer.h"

namespace slamdb {
namespace {

enum class Mode { kInitializing, kTracking, kLost };

FrameRecord StartRecord(const Frame& frame) {
  FrameRecord record;
  record.frame_id = frame.id;
  record.timestamp = frame.timestamp;
  record.image_path = frame.image_path;
  record.extract_ms = frame.extract_ms;
  record.status = FrameStatus::kLost;
  if (frame.features == nullptr) {
    record.reason = FailureReason::kUnreadableImage;
  } else {
    record.keypoints = frame.features->keypoints;
    record.descriptors = frame.features->descriptors;
  }
  return record;
}

void MarkLost(FailureReason reason, FrameRecord* record) {
  record->status = FrameStatus::kLost;
  record->reason = reason;
  record->map_id = kInvalidMapId;
  record->cam_from_world.reset();
}

std::vector<point3d_t> SortedUnique(std::vector<point3d_t> ids) {
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
}

}  // namespace

bool TrackerOptions::Check() const {
  return initializer.Check() && motion_model.Check() &&
         reference_keyframe.Check() && local_map.Check() &&
         relocalized_radius_factor > 0 &&
         (predicted_pose_radius_factor == 0 ||
          predicted_pose_radius_factor >= 1) &&
         min_inliers >= 0 && min_inliers_from_prediction >= 0 &&
         min_inliers_from_prediction <= min_inliers &&
         predicted_pose_min_keypoint_share >= 0 && expected_keypoints >= 0 &&
         predicted_pose_min_visible_share >= 0 && predicted_pose_min_visible_share <= 1 &&
         min_inliers_after_relocalization >= 0 &&
         recent_relocalization_s >= 0 && pose_optimization.Check() &&
         keyframes.Check() && relocalization.Check() &&
         min_keyframes_to_keep_map >= 0 && reinit_after_frames >= 0 &&
         initialize_from_frame >= 0;
}

struct Tracker::Impl {
  Impl(const TrackerOptions& options, const Camera& camera,
       const std::vector<double>& scale_factors, IdSource* ids)
      : options(options),
        camera(camera, scale_factors),
        ids(ids),
        initializer(options.initializer, &this->camera),
        relocalizer(options.relocalization) {
    THROW_CHECK(options.Check());
    THROW_CHECK(ids != nullptr);
  }

  TrackOutput Track(const Frame& frame, const MapSnapshot& active_map,
                    const std::vector<MapSnapshot>& other_maps, bool mapping_idle);

  // One frame in each mode.
  void Initialize(const Frame& frame, TrackOutput* out);
  void TrackFrame(const Frame& frame, bool mapping_idle, TrackOutput* out);
  void Relocalize(const Frame& frame, bool mapping_idle, TrackOutput* out);

  // The end of a successful track or relocalization: record, velocity,
  // reference keyframe, point statistics, keyframe decision; `frame`
  // becomes the last frame.
  // `weak_tracking`: tracked with fewer than min_inliers (from the
  // prediction alone).
  void AcceptFrame(TrackedFrame frame, frame_t best_keyframe,
                   std::vector<point3d_t> visible, bool mapping_idle,
                   bool update_velocity, bool weak_tracking, TrackOutput* out);
  // AcceptFrame's keyframe decision; a new keyframe is proposed to the map.
  void DecideKeyframe(const TrackedFrame& frame, frame_t best_keyframe,
                      bool mapping_idle, bool weak_tracking, TrackOutput* out);
  // Tracking failed on `frame`: lost, and either relocalization from the
  // next frame on or (for a young map) a new initialization.
  void LoseTracking(const Frame& frame, const TrackedFrame& tracked,
                    FailureReason reason, TrackOutput* out);
  // The fallback before LoseTracking (predicted_pose_radius_factor): the
  // local map around `predicted`; on success the frame is accepted.
  bool TrackFromPrediction(const TrackedFrame& last_view,
                           const Rigid3d& predicted, bool mapping_idle,
                           const TrackedFrame& tracked, TrackOutput* out);
  // While pose_uncertain: relocalizes the tracked frame as well and takes
  // that pose when it has more inliers than tracking's `tracked_inliers`;
  // true when it did (the frame is accepted).
  bool Reanchor(const TrackedFrame& tracked, int tracked_inliers,
                bool mapping_idle, TrackOutput* out);
  // A relocalization less than recent_relocalization_s before `timestamp`:
  // tracking needs min_inliers_after_relocalization.
  bool RecentlyRelocalized(double timestamp) const {
    return last_relocalization_id != kInvalidFrameId &&
           timestamp - last_relocalization_time < options.recent_relocalization_s;
  }
  // The active map was merged into `merged_into` (the snapshot's map): the
  // tracker's poses move with it and tracking goes on there.
  void FollowMerge(const MapSnapshot& merged_into, const MergedMap& merged);
  // Gives up the active map: `frame` is the new initialization reference.
  void StartNewInitialization(const Frame& frame);
  // Relocalization in map_; on success tracking goes on in it, on failure
  // failed_relocalizations counts one more.
  bool TryRelocalize(const Frame& frame, bool mapping_idle, TrackOutput* out);
  // The frame's maps, in one walk over the other maps: map_ (the active
  // snapshot when it is the tracker's map, or the tracker's map among the
  // others; a merge of it followed first), others_ (the rest) and the
  // relocalizers of the other maps still there.
  void TakeSnapshots(const MapSnapshot& active_map, const std::vector<MapSnapshot>& other_maps,
                     bool has_map);
  // Relocalization of `frame` in the other maps (others_, by id); on
  // success map_ is the map it worked in, `result` its result.
  bool RelocalizeInOtherMaps(TrackedFrame* frame, RelocalizationResult* result);
  // The reference keyframe as of the current map: the snapshot's copy once
  // the owner applied it.
  void RefreshReferenceKeyframe();

  const Map& map() const { return *map_; }

  const TrackerOptions options;
  const TrackingCamera camera;
  IdSource* const ids;
  MonocularInitializer initializer;
  Relocalizer relocalizer;

  frame_t last_input_id = kInvalidFrameId;
  int64_t frames_seen = 0;  // Frames given to Track, this one included.
  Mode mode = Mode::kInitializing;
  bool had_map = false;  // A later map is a re-initialization.

  // The other maps of the atlas given with this frame, and a relocalizer
  // for each (each caches its map's keyframe database).
  std::vector<MapSnapshot> others_;
  std::map<map_t, Relocalizer> other_relocalizers_;

  // The active map: its id and the latest snapshot of it (at first the
  // initial map as proposed, until the owner's snapshot shows it).
  map_t map_id = kInvalidMapId;
  MapSnapshot map_;
  TrackedFrame last_frame;
  // Pose increment per frame (cam_from_world of frame k+1 times the inverse
  // of frame k's); none right after initialization gaps or relocalization.
  std::optional<Rigid3d> velocity;
  // The reference keyframe; `reference_pending` while it is a keyframe this
  // tracker proposed that the snapshot does not show yet.
  Keyframe reference_keyframe;
  bool reference_pending = false;
  frame_t last_keyframe_id = kInvalidFrameId;
  int keyframes_in_map = 0;
  frame_t last_relocalization_id = kInvalidFrameId;
  double last_relocalization_time = 0;
  int failed_relocalizations = 0;
  // Initializing after failed relocalizations: map_ is the lost map, tried
  // first on every frame (relocalize_while_initializing).
  bool relocalize_in_lost_map = false;
  Rigid3d lost_pose;  // The lost map's last tracked pose, a PnP hypothesis.
  // The last frame was tracked from the predicted pose alone: its pose may
  // have drifted (a long blur does that), so the frames after it are also
  // relocalized (Reanchor) until one is tracked the usual way.
  bool pose_uncertain = false;
};

TrackOutput Tracker::Impl::Track(const Frame& frame,
                                 const MapSnapshot& active_map,
                                 const std::vector<MapSnapshot>& other_maps,
                                 bool mapping_idle) {
  const Timer timer;
  THROW_CHECK_GT(frame.id, last_input_id);
  last_input_id = frame.id;
  ++frames_seen;
  TrackOutput out;
  out.record = StartRecord(frame);
  if (frame.features != nullptr) {
    TakeSnapshots(active_map, other_maps,
                  mode != Mode::kInitializing || relocalize_in_lost_map);
    switch (mode) {
      case Mode::kInitializing: {
        if (relocalize_in_lost_map) {
          const Timer stage;
          const bool relocalized = TryRelocalize(frame, mapping_idle, &out);
          out.timings.relocalize_ms = stage.ElapsedMs() - out.timings.keyframe_ms;
          if (relocalized) break;
        }
        const Timer stage;
        Initialize(frame, &out);
        out.timings.initialize_ms = stage.ElapsedMs();
        break;
      }
      case Mode::kTracking:
        TrackFrame(frame, mapping_idle, &out);
        break;
      case Mode::kLost: {
        const Timer stage;
        Relocalize(frame, mapping_idle, &out);
        out.timings.relocalize_ms =
            stage.ElapsedMs() - out.timings.keyframe_ms;
        break;
      }
    }
  }
  out.record.track_ms = frame.extract_ms + timer.ElapsedMs();
  others_.clear();
  return out;
}

void Tracker::Impl::TakeSnapshots(const MapSnapshot& active_map,
                                  const std::vector<MapSnapshot>& other_maps, bool has_map) {
  if (has_map && active_map != nullptr && active_map->id() != map_id) {
    if (const MergedMap* merged = active_map->FindMergedMap(map_id)) {
      FollowMerge(active_map, *merged);
    }
  }
  if (has_map && active_map != nullptr && active_map->id() == map_id) map_ = active_map;
  others_.clear();
  std::map<map_t, Relocalizer> relocalizers;  // Only for maps still there.
  for (const MapSnapshot& other : other_maps) {
    if (other == nullptr) continue;
    auto it = other_relocalizers_.find(other->id());
    if (it != other_relocalizers_.end()) relocalizers.emplace(it->first, std::move(it->second));
    // The tracker's map may be one of them until its proposals make it the
    // active one.
    if (has_map && other->id() == map_id) {
      map_ = other;
    } else {
      others_.push_back(other);
    }
  }
  other_relocalizers_ = std::move(relocalizers);
}

void Tracker::Impl::FollowMerge(const MapSnapshot& merged_into, const MergedMap& merged) {
  const Sim3d& s = merged.this_from_merged;
  map_id = merged_into->id();
  map_ = merged_into;
  last_frame.cam_from_world = MovePose(last_frame.cam_from_world, s);
  lost_pose = MovePose(lost_pose, s);
  if (velocity) velocity->translation *= s.scale;  // A motion between cameras.
  if (map_->HasKeyframe(reference_keyframe.frame_id)) {
    RefreshReferenceKeyframe();
  } else {
    reference_keyframe.cam_from_world = MovePose(reference_keyframe.cam_from_world, s);
  }
  keyframes_in_map = static_cast<int>(map_->NumKeyframes());
}

void Tracker::Impl::Initialize(const Frame& frame, TrackOutput* out) {
  FrameRecord& record = out->record;
  if (!had_map && frames_seen <= options.initialize_from_frame) {
    MarkLost(FailureReason::kNotInitialized, &record);
    return;
  }
  InitializationAttempt attempt = initializer.Process(frame, ids);
  if (attempt.reference_matches.other_frame_id != kInvalidFrameId) {
    record.frame_matches.push_back(attempt.reference_matches);
  }
  if (!attempt.success) {
    MarkLost(attempt.reason, &record);
    return;
  }
  const MapReason reason = had_map ? MapReason::kReinit : MapReason::kInit;
  map_id = attempt.map->id();
  map_ = std::make_shared<const Map>(*attempt.map);
  const int num_points = static_cast<int>(map_->NumPoints());
  out->proposals.push_back(InitialMapProposal{std::move(*attempt.map), reason});

  std::ostringstream detail;
  detail << TwoViewModelName(attempt.two_view->model) << ", " << num_points
         << " points, reference frame " << attempt.reference_frame_id;
  out->events.push_back({had_map ? EventType::kReinit : EventType::kInit,
                         frame.id, map_id, detail.str()});
  out->row_updates.push_back(
      {attempt.reference_frame_id, map_id, Rigid3d(), /*is_keyframe=*/true});

  TrackedFrame tracked = TrackedFrame::FromFrame(frame);
  tracked.cam_from_world = attempt.cam_from_world;
  tracked.point_ids = attempt.point_ids;
  record.status = FrameStatus::kTracked;
  record.reason = FailureReason::kNone;
  record.map_id = map_id;
  record.cam_from_world = tracked.cam_from_world;
  record.is_keyframe = true;
  record.point_matches = PointMatchesOf(tracked);
  record.num_matched_points = static_cast<int>(record.point_matches.size());

  // The two views' motion spread over the frames between them predicts
  // the next frame (the reference keyframe fallback covers a bad guess).
  const frame_t gap = frame.id - attempt.reference_frame_id;
  velocity = ScaleMotion(tracked.cam_from_world, 1.0 / std::max<frame_t>(gap, 1));
  reference_keyframe = map_->keyframe(frame.id);
  reference_pending = false;
  last_keyframe_id = frame.id;
  keyframes_in_map = 2;
  last_relocalization_id = kInvalidFrameId;
  failed_relocalizations = 0;
  relocalize_in_lost_map = false;
  had_map = true;
  mode = Mode::kTracking;
  last_frame = std::move(tracked);
}

void Tracker::Impl::RefreshReferenceKeyframe() {
  if (map().HasKeyframe(reference_keyframe.frame_id)) {
    reference_keyframe = map().keyframe(reference_keyframe.frame_id);
    reference_pending = false;
  }
}

void Tracker::Impl::TrackFrame(const Frame& frame, bool mapping_idle,
                               TrackOutput* out) {
  TrackedFrame tracked = TrackedFrame::FromFrame(frame);
  const frame_t gap = std::max<frame_t>(1, frame.id - last_frame.id);
  const Rigid3d predicted =
      velocity ? ScaleMotion(*velocity, static_cast<double>(gap)) *
                     last_frame.cam_from_world
               : last_frame.cam_from_world;
  out->record.rough_cam_from_world = predicted;
  RefreshReferenceKeyframe();

  // The last frame's points: a keyframe's as the map now has them (local
  // mapping may have added some). No search grid needed.
  TrackedFrame last_view;
  last_view.id = last_frame.id;
  last_view.features = last_frame.features;
  last_view.cam_from_world = last_frame.cam_from_world;
  last_view.point_ids = map().HasKeyframe(last_frame.id)
                            ? map().keyframe(last_frame.id).point_ids
                            : last_frame.point_ids;

  const Timer timer;
  StageResult stage;
  if (velocity) {
    tracked.cam_from_world = predicted;
    stage = TrackWithMotionModel(map(), last_view, camera, options.motion_model,
                                 options.pose_optimization, &tracked);
  }
  if (!stage.success) {
    tracked.cam_from_world = last_frame.cam_from_world;
    stage = TrackReferenceKeyframe(map(), reference_keyframe, camera,
                                   options.reference_keyframe,
                                   options.pose_optimization, &tracked);
  }
  out->timings.frame_ms = timer.ElapsedMs();
  if (!stage.success) {
    if (!TrackFromPrediction(last_view, predicted, mapping_idle, tracked,
                             out)) {
      LoseTracking(frame, tracked, stage.reason, out);
    }
    return;
  }

  const bool recently_relocalized = RecentlyRelocalized(frame.timestamp);
  const double radius_factor = last_relocalization_id == last_frame.id
                                   ? options.relocalized_radius_factor
                                   : 1.0;
  const int min_inliers = recently_relocalized
                              ? options.min_inliers_after_relocalization
                              : options.min_inliers;
  LocalMapTrackingResult local =
      TrackLocalMap(map(), camera, options.local_map, options.pose_optimization,
                    radius_factor, min_inliers, &tracked);
  out->timings.local_map_ms = local.build_ms;
  out->timings.search_ms = local.search_ms;
  out->timings.pose_ms = local.pose_ms;
  if (!local.stage.success) {
    if (!TrackFromPrediction(last_view, predicted, mapping_idle, tracked,
                             out)) {
      LoseTracking(frame, tracked, FailureReason::kTrackingFailed, out);
    }
    return;
  }
  if (pose_uncertain && Reanchor(tracked, local.stage.num_inliers, mapping_idle, out)) {
    return;
  }
  pose_uncertain = false;
  AcceptFrame(std::move(tracked), local.local_map.best_keyframe,
              std::move(local.visible), mapping_idle, /*update_velocity=*/true,
              /*weak_tracking=*/false, out);
}

bool Tracker::Impl::TrackFromPrediction(const TrackedFrame& last_view,
                                        const Rigid3d& predicted,
                                        bool mapping_idle,
                                        const TrackedFrame& tracked,
                                        TrackOutput* out) {
  if (options.predicted_pose_radius_factor <= 0 || !velocity) return false;
  if (tracked.NumKeypoints() < options.predicted_pose_min_keypoint_share *
                                   options.expected_keypoints) {
    return false;
  }
  // Not right after a relocalization: its stricter inlier count and wider
  // first search are TrackFrame's.
  if (last_relocalization_id == last_frame.id) return false;
  std::vector<point3d_t> seeds;
  for (point3d_t id : last_view.point_ids) {
    if (id != kInvalidPoint3dId) seeds.push_back(id);
  }
  for (point3d_t id : reference_keyframe.point_ids) {
    if (id != kInvalidPoint3dId) seeds.push_back(id);
  }
  const bool recently_relocalized = RecentlyRelocalized(tracked.timestamp);
  // Right after a relocalization the stricter count holds; else a weaker
  // one than TrackFrame's (ORB-SLAM3 accepts 15 inliers where its IMU
  // predicts the pose, and more than 10 while recently lost).
  const int min_inliers = recently_relocalized
                              ? options.min_inliers_after_relocalization
                              : options.min_inliers_from_prediction;
  // A copy: on failure the frame is lost with the failed stage's matches
  // (the recovery worker reads them).
  TrackedFrame attempt = tracked;
  attempt.cam_from_world = predicted;
  LocalMapTrackingResult local = TrackLocalMapFromPose(
      map(), SortedUnique(std::move(seeds)), camera, options.local_map,
      options.pose_optimization, options.predicted_pose_radius_factor,
      min_inliers, &attempt);
  out->timings.local_map_ms += local.build_ms;
  out->timings.search_ms += local.search_ms;
  out->timings.pose_ms += local.pose_ms;
  if (!local.stage.success ||
      local.stage.num_inliers <
          options.predicted_pose_min_visible_share * local.visible.size()) {
    return false;
  }
  if (pose_uncertain && Reanchor(tracked, local.stage.num_inliers, mapping_idle, out)) {
    return true;
  }
  pose_uncertain = true;
  const bool weak = local.stage.num_inliers < options.min_inliers;
  AcceptFrame(std::move(attempt), local.local_map.best_keyframe,
              std::move(local.visible), mapping_idle, /*update_velocity=*/true,
              weak, out);
  return true;
}

bool Tracker::Impl::Reanchor(const TrackedFrame& tracked, int tracked_inliers,
                             bool mapping_idle, TrackOutput* out) {
  const Timer timer;
  TrackedFrame frame = tracked;
  RelocalizationResult result =
      relocalizer.Relocalize(map_, camera, options.local_map,
                             options.pose_optimization, last_frame.cam_from_world,
                             &frame);
  out->timings.relocalize_ms += timer.ElapsedMs();
  if (!result.success || result.num_inliers <= tracked_inliers) return false;
  std::ostringstream detail;
  detail << result.num_inliers << " inliers, re-anchored after tracking from "
         << "the predicted pose (" << tracked_inliers << " inliers)";
  out->events.push_back(
      {EventType::kRelocalization, frame.id, map_id, detail.str()});
  // Not a relocalization for the stricter inlier count and keyframe rules:
  // tracking never stopped. The jump must not enter the velocity.
  pose_uncertain = false;
  velocity.reset();
  AcceptFrame(std::move(frame), result.local_map.best_keyframe,
              std::move(result.visible), mapping_idle,
              /*update_velocity=*/false, /*weak_tracking=*/false, out);
  return true;
}

void Tracker::Impl::Relocalize(const Frame& frame, bool mapping_idle,
                               TrackOutput* out) {
  if (TryRelocalize(frame, mapping_idle, out)) return;
  MarkLost(FailureReason::kRelocalizationFailed, &out->record);
  if (options.reinit_after_frames > 0 &&
      failed_relocalizations >= options.reinit_after_frames) {
    const Rigid3d pose = last_frame.cam_from_world;
    StartNewInitialization(frame);
    relocalize_in_lost_map = options.relocalize_while_initializing;
    lost_pose = pose;
  }
}

bool Tracker::Impl::TryRelocalize(const Frame& frame, bool mapping_idle,
                                  TrackOutput* out) {
  TrackedFrame tracked = TrackedFrame::FromFrame(frame);
  RelocalizationResult result = relocalizer.Relocalize(
      map_, camera, options.local_map, options.pose_optimization,
      relocalize_in_lost_map ? lost_pose : last_frame.cam_from_world, &tracked);
  out->record.rough_cam_from_world = result.pnp_cam_from_world;
  map_t lost_map = kInvalidMapId;
  if (!result.success) {
    if (!RelocalizeInOtherMaps(&tracked, &result)) {
      ++failed_relocalizations;
      return false;
    }
    lost_map = map_id;
    map_id = map_->id();
    keyframes_in_map = static_cast<int>(map_->NumKeyframes());
    out->record.rough_cam_from_world = result.pnp_cam_from_world;
    reference_pending = false;  // A keyframe proposed to the lost map.
  }
  if (relocalize_in_lost_map) {
    // The new map's initialization is dropped: nothing of it was proposed.
    initializer.Reset();
    relocalize_in_lost_map = false;
  }
  std::ostringstream detail;
  detail << result.num_inliers << " inliers after "
         << failed_relocalizations << " failed frames";
  if (lost_map != kInvalidMapId) detail << ", in map " << map_id << " (lost in map " << lost_map << ")";
  out->events.push_back(
      {EventType::kRelocalization, frame.id, map_id, detail.str()});
  last_relocalization_id = frame.id;
  last_relocalization_time = frame.timestamp;
  failed_relocalizations = 0;
  mode = Mode::kTracking;
  velocity.reset();
  pose_uncertain = false;
  AcceptFrame(std::move(tracked), result.local_map.best_keyframe,
              std::move(result.visible), mapping_idle,
              /*update_velocity=*/false, /*weak_tracking=*/false, out);
  return true;
}

bool Tracker::Impl::RelocalizeInOtherMaps(TrackedFrame* frame, RelocalizationResult* result) {
  for (const MapSnapshot& other : others_) {
    auto it = other_relocalizers_.find(other->id());
    if (it == other_relocalizers_.end()) {
      it = other_relocalizers_.emplace(other->id(), Relocalizer(options.relocalization)).first;
    }
    TrackedFrame attempt = *frame;
    RelocalizationResult r = it->second.Relocalize(other, camera, options.local_map,
                                                   options.pose_optimization, std::nullopt,
                                                   &attempt);
    if (!r.success) continue;
    *frame = std::move(attempt);
    *result = std::move(r);
    map_ = other;
    return true;
  }
  return false;
}

void Tracker::Impl::AcceptFrame(TrackedFrame frame, frame_t best_keyframe,
                                std::vector<point3d_t> visible,
                                bool mapping_idle, bool update_velocity,
                                bool weak_tracking, TrackOutput* out) {
  const Timer timer;
  FrameRecord& record = out->record;
  record.status = FrameStatus::kTracked;
  record.reason = FailureReason::kNone;
  record.map_id = map_id;
  record.cam_from_world = frame.cam_from_world;
  record.point_matches = PointMatchesOf(frame);
  record.num_matched_points = static_cast<int>(record.point_matches.size());

  if (update_velocity && last_frame.id != kInvalidFrameId) {
    const frame_t gap = std::max<frame_t>(1, frame.id - last_frame.id);
    velocity = ScaleMotion(
        frame.cam_from_world * last_frame.cam_from_world.Inverse(),
        1.0 / static_cast<double>(gap));
  }

  // ORB-SLAM's reference keyframe: the one sharing most points, except that
  // a keyframe just proposed stays the reference until the map shows it (or
  // it is overdue: the owner may have dropped it).
  RefreshReferenceKeyframe();
  const bool keep_pending =
      reference_pending &&
      frame.id - reference_keyframe.frame_id <= options.keyframes.max_frames;
  if (!keep_pending && best_keyframe != kInvalidFrameId) {
    reference_keyframe = map().keyframe(best_keyframe);
    reference_pending = false;
  }
  record.frame_matches.push_back(
      MatchesThroughPoints(frame, reference_keyframe, "keyframe"));

  PointStatsProposal stats;
  stats.map_id = map_id;
  stats.visible = SortedUnique(std::move(visible));
  stats.found = SortedUnique(frame.MatchedPointIds());
  out->proposals.push_back(std::move(stats));

  DecideKeyframe(frame, best_keyframe, mapping_idle, weak_tracking, out);
  last_frame = std::move(frame);
  out->timings.keyframe_ms = timer.ElapsedMs();
}

void Tracker::Impl::DecideKeyframe(const TrackedFrame& frame,
                                   frame_t best_keyframe, bool mapping_idle,
                                   bool weak_tracking, TrackOutput* out) {
  FrameRecord& record = out->record;
  KeyframeDecisionInput input;
  input.frame_id = frame.id;
  input.last_keyframe_id = last_keyframe_id;
  input.last_relocalization_id = last_relocalization_id;
  input.num_keyframes_in_map = keyframes_in_map;
  input.num_inliers = record.num_matched_points;
  input.reference_tracked_points = CountTrackedPoints(
      map(), reference_keyframe,
      keyframes_in_map <= 2 ? 2 : options.keyframes.min_observations,
      reference_pending ? 1 : 0);
  input.mapping_idle = mapping_idle;
  input.weak_tracking = weak_tracking;
  input.young_map = keyframes_in_map < options.min_keyframes_to_keep_map;
  if (reference_keyframe.features && reference_keyframe.features->size() > 0) {
    input.keypoint_share = static_cast<double>(frame.features->size()) /
                           static_cast<double>(reference_keyframe.features->size());
  }
  if (options.keyframes.min_baseline_depth_ratio > 0) {
    input.baseline_depth_ratio =
        BaselineDepthRatio(map(), frame.cam_from_world, frame.point_ids, reference_keyframe);
  }
  const bool need = NeedNewKeyframe(input, options.keyframes);
  if (!need && !mapping_idle) {
    KeyframeDecisionInput idle = input;
    idle.mapping_idle = true;
    out->keyframe_deferred = NeedNewKeyframe(idle, options.keyframes);
  }
  if (!need && (options.frames_follow_keyframes || options.frames_follow_corrections)) {
    // Its final pose follows this keyframe's (app's FramePoseLinks); a
    // keyframe the map does not hold yet cannot be followed: the best one.
    record.reference_keyframe_id =
        map().HasKeyframe(reference_keyframe.frame_id) ? reference_keyframe.frame_id
                                                       : best_keyframe;
  }
  if (!need) return;
  Keyframe keyframe;
  keyframe.frame_id = frame.id;
  keyframe.timestamp = frame.timestamp;
  keyframe.cam_from_world = frame.cam_from_world;
  keyframe.features = frame.features;
  keyframe.point_ids = frame.point_ids;
  reference_keyframe = keyframe;
  reference_pending = true;
  out->proposals.push_back(KeyframeProposal{map_id, std::move(keyframe)});
  record.is_keyframe = true;
  last_keyframe_id = frame.id;
  ++keyframes_in_map;
}

void Tracker::Impl::LoseTracking(const Frame& frame, const TrackedFrame& tracked,
                                 FailureReason reason, TrackOutput* out) {
  MarkLost(reason, &out->record);
  if (tracked.NumMatches() > 0) {
    out->record.frame_matches.push_back(
        MatchesThroughPoints(tracked, reference_keyframe, "keyframe"));
  }
  const bool give_up = keyframes_in_map < options.min_keyframes_to_keep_map;
  std::string detail = ToString(reason);
  if (give_up) detail += "; map too young, initializing anew";
  out->events.push_back({EventType::kLost, frame.id, map_id, detail});
  velocity.reset();
  pose_uncertain = false;
  if (give_up) {
    StartNewInitialization(frame);
  } else {
    mode = Mode::kLost;
    failed_relocalizations = 0;
  }
}

void Tracker::Impl::StartNewInitialization(const Frame& frame) {
  mode = Mode::kInitializing;
  relocalize_in_lost_map = false;
  initializer.Reset();
  initializer.SetReference(frame);
  last_frame = TrackedFrame();
  velocity.reset();
  pose_uncertain = false;
  reference_pending = false;
}

Tracker::Tracker(const TrackerOptions& options, const Camera& camera,
                 const std::vector<double>& scale_factors, IdSource* ids)
    : impl_(std::make_unique<Impl>(options, camera, scale_factors, ids)) {}

Tracker::~Tracker() = default;

void Tracker::ResumeLost(const MapSnapshot& map, frame_t last_frame_id) {
  THROW_CHECK(map != nullptr && map->NumKeyframes() > 0);
  Impl& t = *impl_;
  THROW_CHECK_EQ(t.last_input_id, kInvalidFrameId);
  t.last_input_id = last_frame_id;
  t.mode = Mode::kLost;
  t.had_map = true;
  t.map_id = map->id();
  t.map_ = map;
  const std::vector<frame_t> ids = map->KeyframeIds();
  const frame_t newest = *std::max_element(ids.begin(), ids.end());
  t.reference_keyframe = map->keyframe(newest);
  t.reference_pending = false;
  t.last_keyframe_id = newest;
  t.keyframes_in_map = static_cast<int>(map->NumKeyframes());
  t.failed_relocalizations = 0;
  t.velocity.reset();
  t.last_frame = TrackedFrame();
}

TrackOutput Tracker::Track(const Frame& frame, const MapSnapshot& active_map,
                           const std::vector<MapSnapshot>& other_maps, bool mapping_idle) {
  return impl_->Track(frame, active_map, other_maps, mapping_idle);
}

TrackOutput Tracker::Track(const Frame& frame, const MapSnapshot& active_map,
                           bool mapping_idle) {
  return impl_->Track(frame, active_map, {}, mapping_idle);
}

}  // namespace slamdb
