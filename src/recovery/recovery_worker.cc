#include "recovery/recovery_worker.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <deque>

#include "util/check.h"
#include "util/timer.h"

namespace slamdb {
namespace {

std::shared_ptr<const FrameFeatures> FeaturesOf(FrameRecord* record) {
  auto features = std::make_shared<FrameFeatures>();
  features->keypoints = std::move(record->keypoints);
  features->descriptors = std::move(record->descriptors);
  return features;
}

// Frames between `id` and the map's keyframe nearest to it.
frame_t GapToNearestKeyframe(const Map& map, frame_t id) {
  frame_t gap = std::numeric_limits<frame_t>::max();
  for (const auto& [kf_id, kf] : map.keyframes()) {
    gap = std::min(gap, kf_id > id ? kf_id - id : id - kf_id);
  }
  return gap;
}

// Walk points of a frame are triangulated with the recovered frame this many
// frames after it (or the farthest there is): two neighbouring frames have
// so little parallax that most of their points would be rejected or too
// uncertain in depth, and the walk's scale drifted with them (KITTI
// initialized at frame 60: recovered-frame ATE 2.7 m pairing neighbours,
// 0.8 m pairing every third frame; four frames apart share too few).
constexpr size_t kWalkBaselineFrames = 3;

// Walk point ids start here, far above any map's (IdSource counts from 0).
constexpr point3d_t kFirstWalkPointId = point3d_t{1} << 62;

// A posed view as the triangulator takes it: point_ids from `matches`.
Keyframe ViewOf(frame_t id, const Rigid3d& cam_from_world,
                std::shared_ptr<const FrameFeatures> features,
                const std::vector<PointMatch>& matches) {
  Keyframe view;
  view.frame_id = id;
  view.cam_from_world = cam_from_world;
  view.point_ids.assign(features->size(), kInvalidPoint3dId);
  for (const PointMatch& m : matches) view.point_ids[m.keypoint_idx] = m.point_id;
  view.features = std::move(features);
  return view;
}

// How far apart new pairs of two neighbouring frames may lie: a margin over
// the largest image displacement of the pairs they already share (0, no
// bound, when they share too few to tell).
double MaxDisparity(const FrameFeatures& a, const FrameFeatures& b,
                    const std::vector<std::pair<int32_t, int32_t>>& pairs) {
  constexpr size_t kMinPairs = 20;
  constexpr double kFactor = 1.5, kMarginPx = 20;
  if (pairs.size() < kMinPairs) return 0;
  double max_d2 = 0;
  for (const auto& [ia, ib] : pairs) {
    const double du = a.keypoints[ia].u - b.keypoints[ib].u;
    const double dv = a.keypoints[ia].v - b.keypoints[ib].v;
    max_d2 = std::max(max_d2, du * du + dv * dv);
  }
  return kFactor * std::sqrt(max_d2) + kMarginPx;
}

// New walk points of a view lie no nearer than this share of the nearest
// point it already sees: the search then skips the part of each epipolar
// line where only nearer (or negative) depths project.
constexpr double kNearDepthFactor = 0.5;

// The depth in `cam_from_world` of the nearest point of `matches` (map or
// walk points) in front of it, times kNearDepthFactor; 0 if none.
double NearDepth(const Rigid3d& cam_from_world,
                 const std::vector<PointMatch>& matches, const Map& map,
                 const WalkPoints& walk_points) {
  double nearest = std::numeric_limits<double>::infinity();
  for (const PointMatch& m : matches) {
    const auto walk = walk_points.find(m.point_id);
    if (walk == walk_points.end() && !map.HasPoint(m.point_id)) continue;
    const Eigen::Vector3d& x = walk != walk_points.end()
                                   ? walk->second.position
                                   : map.point(m.point_id).position;
    const double z = (cam_from_world * x).z();
    if (z > 0) nearest = std::min(nearest, z);
  }
  return std::isfinite(nearest) ? kNearDepthFactor * nearest : 0.0;
}

// A walk point seen by keypoint `idx` of `view` (ORB-SLAM's
// UpdateNormalAndDepth with one observation).
MapPoint WalkPointOf(point3d_t id, const Eigen::Vector3d& position,
                     const Keyframe& view, int idx,
                     const TrackingCamera& camera) {
  MapPoint p;
  p.id = id;
  p.position = position;
  const uint8_t* d = view.DescriptorOf(idx);
  std::copy(d, d + kDescriptorBytes, p.descriptor.begin());
  p.normal = (position - view.Center()).normalized();
  p.SetDistanceRange(view, idx, camera.ScaleFactors());
  p.origin = PointOrigin::kRecovery;
  return p;
}

void AddStepTimes(const FrameRegistrationResult& r, FrameRecovery* out) {
  out->neighbor_search_ms += r.neighbor_search_ms;
  out->pnp_ms += r.pnp_ms;
  out->pnp_refine_ms += r.pnp_refine_ms;
  out->local_search_ms += r.local_search_ms;
  out->final_refine_ms += r.final_refine_ms;
}

}  // namespace

bool IsNovelRecoveredFrame(const RecoveryOptions& options, const Map& map,
                           const NovelFrameQuery& frame) {
  if (frame.best_keyframe == kInvalidFrameId || !map.HasKeyframe(frame.best_keyframe) ||
      GapToNearestKeyframe(map, frame.frame_id) < options.keyframe_min_gap) {
    return false;
  }
  if (static_cast<double>(frame.num_keypoints) <
      options.keyframe_min_keypoint_share * options.expected_keypoints) {
    return false;
  }
  const Keyframe& best = map.keyframe(frame.best_keyframe);
  if (frame.num_inliers >=
      options.keyframe_ref_ratio * CountTrackedPoints(map, best, options.keyframe_min_observations)) {
    return false;
  }
  return options.keyframe_min_baseline_depth_ratio <= 0 ||
         BaselineDepthRatio(map, frame.cam_from_world, frame.point_ids, best) >=
             options.keyframe_min_baseline_depth_ratio;
}

bool RecoveryOptions::Check() const {
  return registration.Check() && max_consecutive_failures >= 1 &&
         keyframe_ref_ratio > 0 && keyframe_min_gap >= 1 &&
         keyframe_min_observations >= 1 && keyframe_min_keypoint_share >= 0 &&
         expected_keypoints >= 0 && keyframe_min_baseline_depth_ratio >= 0;
}

void WriteFrameRecovery(const FrameRecovery& f, map_t map_id, Database* db) {
  if (f.recovered) {
    db->UpdateFrameRecovered(f.frame_id, map_id, f.cam_from_world, f.recover_ms,
                             f.is_keyframe);
    db->WriteRecoveryMatches(f.frame_id, f.neighbor_matches, f.point_matches);
  } else {
    db->UpdateFrameUnrecoverable(f.frame_id, f.reason, f.recover_ms);
  }
}

std::string RecoveryReport::Summary() const {
  std::ostringstream s;
  s << num_recovered << " recovered, " << num_failed << " unrecoverable of "
    << frames.size() << " frames before frame " << trigger.frame_id << " ("
    << ToString(trigger.cause) << ")";
  if (num_keyframes > 0) s << ", " << num_keyframes << " made keyframes";
  if (num_walk_points > 0) {
    s << ", " << num_walk_points << " points triangulated for the walk";
  }
  if (stopped_after_failures) s << ", stopped after consecutive failures";
  return s.str();
}

RecoveryWorker::RecoveryWorker(
    const RecoveryOptions& options, const Camera& camera,
    const std::vector<double>& scale_factors,
    std::shared_ptr<const PairTriangulator> triangulator)
    : options_(options),
      camera_(camera, scale_factors),
      triangulator_(std::move(triangulator)) {
  THROW_CHECK(options_.Check());
}

RecoveryReport RecoveryWorker::Recover(const RecoveryTrigger& trigger,
                                       MapSnapshot map, const Database& db,
                                       RecoverySink* sink) const {
  const Timer total;
  THROW_CHECK(map != nullptr);
  THROW_CHECK(sink != nullptr);
  THROW_CHECK_EQ(map->id(), trigger.map_id);
  RecoveryReport report;
  report.trigger = trigger;

  // The trigger frame: a keyframe of the map, or its committed row.
  RegistrationNeighbor neighbor;
  if (map->HasKeyframe(trigger.frame_id)) {
    neighbor = NeighborFromKeyframe(*map, trigger.frame_id);
  } else {
    std::optional<FrameRecord> record = db.ReadFrameRecord(trigger.frame_id);
    THROW_CHECK_MSG(record && record->cam_from_world,
                    "recovery trigger frame " << trigger.frame_id
                                              << " has no pose in " << db.path());
    neighbor.frame_id = trigger.frame_id;
    neighbor.cam_from_world = *record->cam_from_world;
    for (const PointMatch& m : record->point_matches) {
      if (map->HasPoint(m.point_id)) neighbor.point_matches.push_back(m);
    }
    neighbor.features = FeaturesOf(&*record);
  }
  // The neighbour before the current one (in processing order), for the
  // constant-velocity prediction; the posed frames after the neighbour
  // (nearest first, at most kWalkBaselineFrames), for the walk points, and
  // the keypoint pairs the neighbour shares with the nearest of them.
  std::optional<Rigid3d> previous_pose;
  std::deque<RegistrationNeighbor> later;
  std::vector<std::pair<int32_t, int32_t>> pairs_with_previous;
  const bool triangulate =
      options_.triangulate_points && triangulator_ != nullptr;
  WalkPoints walk_points;
  point3d_t next_walk_point = kFirstWalkPointId;
  bool neighbor_triangulated = false;
  // Walk points of the neighbour with the farthest of `later` (the pairs'
  // image distance bounded by the gap times the nearest one's); returns how
  // many.
  auto add_walk_points = [&]() {
    neighbor_triangulated = true;
    const Keyframe a = ViewOf(neighbor.frame_id, neighbor.cam_from_world,
                              neighbor.features, neighbor.point_matches);
    const size_t gap = std::min(kWalkBaselineFrames, later.size());
    const RegistrationNeighbor& other = later[gap - 1];
    const Keyframe b = ViewOf(other.frame_id, other.cam_from_world,
                              other.features, other.point_matches);
    PairBounds bounds;
    bounds.max_disparity_px =
        gap * MaxDisparity(*a.features, *later.front().features, pairs_with_previous);
    bounds.min_depth =
        NearDepth(neighbor.cam_from_world, neighbor.point_matches, *map, walk_points);
    int n = 0;
    for (const TriangulatedPair& t : triangulator_->Triangulate(a, b, bounds)) {
      const point3d_t pid = next_walk_point++;
      walk_points.emplace(pid, WalkPointOf(pid, t.position, a, t.idx1, camera_));
      neighbor.point_matches.push_back({t.idx1, pid});
      ++n;
    }
    return n;
  };
  // The neighbour becomes the previous one and `next` the neighbour.
  auto advance = [&](RegistrationNeighbor next,
                     std::vector<std::pair<int32_t, int32_t>> pairs) {
    previous_pose = neighbor.cam_from_world;
    later.push_front(std::move(neighbor));
    if (later.size() > kWalkBaselineFrames) later.pop_back();
    pairs_with_previous = std::move(pairs);
    neighbor = std::move(next);
    neighbor_triangulated = false;
  };

  int consecutive_failures = 0;
  for (frame_t id = trigger.frame_id - 1; id >= 0; --id) {
    const std::optional<FrameRow> row = db.ReadFrameRow(id);
    // The run's first frame ends the walk (an earlier run's frames, kept
    // by slamdb_run --map, are not this run's to recover).
    if (!row || row->run_id != db.run_id()) break;
    const bool untracked =
        row->status == FrameStatus::kLost ||
        (options_.retry_unrecoverable &&
         row->status == FrameStatus::kUnrecoverable);
    if (!untracked) {
      if (id == trigger.reference_frame_id && map->HasKeyframe(id)) {
        advance(NeighborFromKeyframe(*map, id), {});
        continue;
      }
      break;
    }
    const Timer timer;
    FrameRecovery out;
    out.frame_id = id;
    out.neighbor_matches.other_frame_id = neighbor.frame_id;
    out.neighbor_matches.kind = "recovery";
    std::optional<FrameRecord> record = db.ReadFrameRecord(id);
    THROW_CHECK(record.has_value());
    out.read_ms = timer.ElapsedMs();
    std::shared_ptr<const FrameFeatures> features;
    if (record->keypoints.empty()) {
      out.reason = row->reason == FailureReason::kUnreadableImage
                       ? FailureReason::kUnreadableImage
                       : FailureReason::kTooFewFeatures;
    } else {
      features = FeaturesOf(&*record);
      const KeypointGrid grid(features->keypoints);
      // Constant velocity, backwards in time.
      const Rigid3d predicted =
          previous_pose
              ? neighbor.cam_from_world * previous_pose->Inverse() *
                    neighbor.cam_from_world
              : neighbor.cam_from_world;
      FrameRegistrationResult r =
          RegisterFrame(*features, grid, *map, neighbor, predicted, camera_,
                        options_.registration, &walk_points);
      // Too few of the neighbour's points: give it walk points and try again.
      if (!r.success && triangulate && !later.empty() && !neighbor_triangulated) {
        const Timer triangulation;
        out.num_walk_points = add_walk_points();
        out.triangulate_ms = triangulation.ElapsedMs();
        report.num_walk_points += out.num_walk_points;
        if (out.num_walk_points > 0) {
          AddStepTimes(r, &out);  // The failed attempt's times count too.
          r = RegisterFrame(*features, grid, *map, neighbor, predicted, camera_,
                            options_.registration, &walk_points);
        }
      }
      AddStepTimes(r, &out);
      if (r.success) {
        out.recovered = true;
        out.cam_from_world = r.cam_from_world;
        for (const PointMatch& m : r.point_matches) {
          if (map->HasPoint(m.point_id)) out.point_matches.push_back(m);
        }
        out.neighbor_matches.pairs = r.neighbor_pairs;
        out.best_keyframe = r.best_keyframe;
        RegistrationNeighbor next;
        next.frame_id = id;
        next.cam_from_world = r.cam_from_world;
        next.features = features;
        next.point_matches = r.point_matches;
        advance(std::move(next), r.neighbor_pairs);
        // Once the walk needed walk points, the map's are running out: every
        // recovered frame gets its own at once, so the frame before it finds
        // them however few map points it sees.
        if (triangulate && !walk_points.empty()) {
          const Timer triangulation;
          const int n = add_walk_points();
          out.num_walk_points += n;
          report.num_walk_points += n;
          out.triangulate_ms += triangulation.ElapsedMs();
        }
        if (options_.insert_keyframes) {
          NovelFrameQuery query;
          query.frame_id = id;
          query.num_keypoints = features->size();
          query.num_inliers = r.num_inliers;
          query.best_keyframe = r.best_keyframe;
          query.cam_from_world = r.cam_from_world;
          for (const PointMatch& m : out.point_matches) query.point_ids.push_back(m.point_id);
          out.is_keyframe = IsNovelRecoveredFrame(options_, *map, query);
        }
      } else {
        out.reason = r.reason;
      }
    }
    out.recover_ms = timer.ElapsedMs();
    if (out.recovered) {
      ++report.num_recovered;
      consecutive_failures = 0;
    } else {
      ++report.num_failed;
      ++consecutive_failures;
    }
    sink->FrameDone(trigger, out);
    if (out.is_keyframe) {
      ++report.num_keyframes;
      Keyframe kf;
      kf.frame_id = id;
      kf.timestamp = row->timestamp;
      kf.cam_from_world = out.cam_from_world;
      kf.features = features;
      kf.point_ids.assign(features->size(), kInvalidPoint3dId);
      for (const PointMatch& m : out.point_matches) {
        kf.point_ids[m.keypoint_idx] = m.point_id;
      }
      kf.from_recovery = true;
      MapSnapshot updated = sink->AddKeyframe(trigger, std::move(kf));
      if (updated != nullptr && updated->id() == trigger.map_id &&
          updated->HasKeyframe(id)) {
        // Go on from the keyframe as local mapping left it (its new points
        // and its adjusted pose).
        map = std::move(updated);
        neighbor = NeighborFromKeyframe(*map, id);
        neighbor_triangulated = false;
      }
    }
    report.frames.push_back(std::move(out));
    if (consecutive_failures >= options_.max_consecutive_failures) {
      report.stopped_after_failures = true;
      break;
    }
  }
  report.total_ms = total.ElapsedMs();
  return report;
}

}  // namespace slamdb
