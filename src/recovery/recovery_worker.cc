#include "recovery/recovery_worker.h"

#include <sstream>

#include "util/check.h"
#include "util/timer.h"

namespace slamdb {
namespace {

// The neighbour a keyframe of `map` makes.
RegistrationNeighbor KeyframeNeighbor(const Map& map, frame_t id) {
  const Keyframe& kf = map.keyframe(id);
  RegistrationNeighbor n;
  n.frame_id = id;
  n.cam_from_world = kf.cam_from_world;
  n.features = kf.features;
  for (size_t i = 0; i < kf.point_ids.size(); ++i) {
    if (kf.point_ids[i] != kInvalidPoint3dId) {
      n.point_matches.push_back({static_cast<int32_t>(i), kf.point_ids[i]});
    }
  }
  return n;
}

std::shared_ptr<const FrameFeatures> FeaturesOf(FrameRecord* record) {
  auto features = std::make_shared<FrameFeatures>();
  features->keypoints = std::move(record->keypoints);
  features->descriptors = std::move(record->descriptors);
  return features;
}

}  // namespace

bool RecoveryOptions::Check() const {
  return registration.Check() && max_consecutive_failures >= 1;
}

std::string RecoveryReport::Summary() const {
  std::ostringstream s;
  s << num_recovered << " recovered, " << num_failed << " unrecoverable of "
    << frames.size() << " frames before frame " << trigger.frame_id << " ("
    << ToString(trigger.cause) << ")";
  if (stopped_after_failures) s << ", stopped after consecutive failures";
  return s.str();
}

RecoveryWorker::RecoveryWorker(const RecoveryOptions& options,
                               const Camera& camera,
                               const std::vector<double>& scale_factors)
    : options_(options), camera_(camera, scale_factors) {
  THROW_CHECK(options_.Check());
}

RecoveryReport RecoveryWorker::Recover(const RecoveryTrigger& trigger,
                                       const Map& map,
                                       const Database& db) const {
  const Timer total;
  THROW_CHECK_EQ(map.id(), trigger.map_id);
  RecoveryReport report;
  report.trigger = trigger;

  // The trigger frame: a keyframe of the map, or its committed row.
  RegistrationNeighbor neighbor;
  if (map.HasKeyframe(trigger.frame_id)) {
    neighbor = KeyframeNeighbor(map, trigger.frame_id);
  } else {
    std::optional<FrameRecord> record = db.ReadFrameRecord(trigger.frame_id);
    THROW_CHECK_MSG(record && record->cam_from_world,
                    "recovery trigger frame " << trigger.frame_id
                                              << " has no pose in " << db.path());
    neighbor.frame_id = trigger.frame_id;
    neighbor.cam_from_world = *record->cam_from_world;
    for (const PointMatch& m : record->point_matches) {
      if (map.HasPoint(m.point_id)) neighbor.point_matches.push_back(m);
    }
    neighbor.features = FeaturesOf(&*record);
  }
  // The neighbour before the current one (in processing order), for the
  // constant-velocity prediction.
  std::optional<Rigid3d> previous_pose;

  int consecutive_failures = 0;
  for (frame_t id = trigger.frame_id - 1; id >= 0; --id) {
    const std::optional<FrameRow> row = db.ReadFrameRow(id);
    if (!row) break;
    if (row->status != FrameStatus::kLost) {
      if (id == trigger.reference_frame_id && map.HasKeyframe(id)) {
        previous_pose = neighbor.cam_from_world;
        neighbor = KeyframeNeighbor(map, id);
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
    if (record->keypoints.empty()) {
      out.reason = row->reason == FailureReason::kUnreadableImage
                       ? FailureReason::kUnreadableImage
                       : FailureReason::kTooFewFeatures;
    } else {
      const std::shared_ptr<const FrameFeatures> features = FeaturesOf(&*record);
      const KeypointGrid grid(features->keypoints);
      // Constant velocity, backwards in time.
      const Rigid3d predicted =
          previous_pose
              ? neighbor.cam_from_world * previous_pose->Inverse() *
                    neighbor.cam_from_world
              : neighbor.cam_from_world;
      const FrameRegistrationResult r =
          RegisterFrame(*features, grid, map, neighbor, predicted, camera_,
                        options_.registration);
      if (r.success) {
        out.recovered = true;
        out.cam_from_world = r.cam_from_world;
        out.point_matches = r.point_matches;
        out.neighbor_matches.pairs = r.neighbor_pairs;
        out.best_keyframe = r.best_keyframe;
        previous_pose = neighbor.cam_from_world;
        neighbor.frame_id = id;
        neighbor.cam_from_world = r.cam_from_world;
        neighbor.features = features;
        neighbor.point_matches = r.point_matches;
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
