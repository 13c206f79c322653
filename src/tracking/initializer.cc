#include "tracking/initializer.h"

#include <algorithm>
#include <limits>

#include <Eigen/SVD>

#include "util/check.h"

namespace slamdb {
namespace {

// Ratio of the largest to the smallest singular value of the calibrated
// homography K^-1 H K: 1 for a rotation, 1 + |t| / d for a translation t
// along the normal of a plane at distance d.
double CalibratedHomographySpread(const Eigen::Matrix3d& H,
                                  const Eigen::Matrix3d& K) {
  const Eigen::Vector3d s =
      Eigen::JacobiSVD<Eigen::Matrix3d>(K.inverse() * H * K).singularValues();
  return s(2) > 0 ? s(0) / s(2) : std::numeric_limits<double>::infinity();
}

// The ledger reason of a failed two-view attempt: no_parallax when the
// initializer found the motion too small to tell (standby, pure rotation),
// not_initialized when it rejected the reconstruction for other causes.
FailureReason ReasonOf(const TwoViewResult& result, const Eigen::Matrix3d& K,
                       const TwoViewOptions& options) {
  switch (result.failure) {
    case TwoViewFailure::kNoParallax:
      return FailureReason::kNoParallax;
    case TwoViewFailure::kTooFewMatches:
      return FailureReason::kTooFewMatches;
    case TwoViewFailure::kAmbiguous:
    case TwoViewFailure::kTooFewPoints:
      // A homography that could not be decomposed because it is nearly a
      // rotation: the camera moved less than 1% of the scene distance.
      if (result.model == TwoViewModel::kHomography &&
          result.best_num_consistent == 0 &&
          CalibratedHomographySpread(result.homography, K) < 1.01) {
        return FailureReason::kNoParallax;
      }
      // Hypotheses were evaluated and none reached the parallax needed.
      if (result.best_num_consistent > 0 &&
          result.parallax_deg < options.min_parallax_deg) {
        return FailureReason::kNoParallax;
      }
      return FailureReason::kNotInitialized;
    case TwoViewFailure::kNone:
      break;
  }
  return FailureReason::kNotInitialized;
}

// Whether 90% of the matches moved less than `max_disparity_px`.
bool IsStandby(const std::vector<PixelMatch>& matches, double max_disparity_px) {
  if (matches.empty()) return false;
  std::vector<double> disparity;
  disparity.reserve(matches.size());
  for (const PixelMatch& m : matches) {
    disparity.push_back((m.second - m.first).norm());
  }
  const size_t k = disparity.size() * 9 / 10;
  std::nth_element(disparity.begin(), disparity.begin() + k, disparity.end());
  return disparity[k] < max_disparity_px;
}

Keyframe MakeKeyframe(frame_t id, double timestamp, const Rigid3d& pose,
                      const std::shared_ptr<const FrameFeatures>& features) {
  Keyframe kf;
  kf.frame_id = id;
  kf.timestamp = timestamp;
  kf.cam_from_world = pose;
  kf.features = features;
  kf.point_ids.assign(features->size(), kInvalidPoint3dId);
  return kf;
}

}  // namespace

bool InitializerOptions::Check() const {
  return min_features >= 0 && min_matches >= 8 && min_model_inliers >= 0 &&
         matching.Check() &&
         standby_disparity_px >= 0 && two_view.Check() && bundle_adjustment.Check() && min_points >= 1;
}

std::optional<Map> BuildInitialMap(const TwoViewReconstruction& rec,
                                   const TrackingCamera& camera,
                                   const InitializerOptions& options,
                                   IdSource* ids) {
  THROW_CHECK(options.Check());
  THROW_CHECK(ids != nullptr);
  THROW_CHECK(rec.reference != nullptr && rec.current != nullptr);
  THROW_CHECK_EQ(rec.matches.size(), rec.points.size());
  THROW_CHECK_NE(rec.reference_id, rec.current_id);
  const size_t n = rec.matches.size();
  if (n < static_cast<size_t>(options.min_points)) return std::nullopt;

  // Two-view bundle adjustment, the reference fixed; points keyed by index.
  BundleAdjustmentProblem problem;
  problem.poses[rec.reference_id] = Rigid3d();
  problem.poses[rec.current_id] = rec.cam_from_world;
  problem.fixed_pose_ids.insert(rec.reference_id);
  problem.observations.reserve(2 * n);
  for (size_t i = 0; i < n; ++i) {
    const point3d_t key = static_cast<point3d_t>(i);
    problem.points[key] = rec.points[i];
    const Keypoint& kr = rec.reference->keypoints[rec.matches[i].first];
    const Keypoint& kc = rec.current->keypoints[rec.matches[i].second];
    problem.observations.push_back(
        {rec.reference_id, key, Eigen::Vector2d(kr.u, kr.v), kr.octave});
    problem.observations.push_back(
        {rec.current_id, key, Eigen::Vector2d(kc.u, kc.v), kc.octave});
  }
  BundleAdjustmentOptions ba_options = options.bundle_adjustment;
  ba_options.scale_factor = camera.ScaleFactor();
  const BundleAdjustmentResult ba = BundleAdjust(problem, camera.K(), ba_options);
  if (!ba.success) return std::nullopt;

  std::vector<char> keep(n, 1);
  for (size_t obs : ba.outlier_observations) keep[obs / 2] = 0;
  const Rigid3d cur_pose = ba.poses.at(rec.current_id);
  std::vector<double> depths;
  for (size_t i = 0; i < n; ++i) {
    if (!keep[i]) continue;
    const Eigen::Vector3d& x = ba.points.at(static_cast<point3d_t>(i));
    if (!(x.z() > 0) || !((cur_pose * x).z() > 0)) {
      keep[i] = 0;
      continue;
    }
    depths.push_back(x.z());
  }
  if (depths.size() < static_cast<size_t>(options.min_points)) {
    return std::nullopt;
  }
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2,
                   depths.end());
  const double median_depth = depths[depths.size() / 2];
  if (!(median_depth > 0)) return std::nullopt;
  const double scale = 1.0 / median_depth;

  Map map(ids->NewMapId());
  Keyframe ref = MakeKeyframe(rec.reference_id, rec.reference_timestamp,
                              Rigid3d(), rec.reference);
  Keyframe cur = MakeKeyframe(
      rec.current_id, rec.current_timestamp,
      Rigid3d(cur_pose.rotation, scale * cur_pose.translation), rec.current);
  std::vector<point3d_t> point_ids;
  for (size_t i = 0; i < n; ++i) {
    if (!keep[i]) continue;
    MapPoint point;
    point.id = ids->NewPointId();
    point.position = scale * ba.points.at(static_cast<point3d_t>(i));
    point.first_keyframe = rec.reference_id;
    point.origin = PointOrigin::kTracking;
    map.AddPoint(point);
    ref.point_ids[rec.matches[i].first] = point.id;
    cur.point_ids[rec.matches[i].second] = point.id;
    point_ids.push_back(point.id);
  }
  map.AddKeyframe(std::move(ref));
  map.AddKeyframe(std::move(cur));
  for (point3d_t id : point_ids) {
    map.UpdateDescriptor(id);
    map.UpdateNormalAndDepth(id, camera.ScaleFactors());
  }
  return map;
}

MonocularInitializer::MonocularInitializer(const InitializerOptions& options,
                                           const TrackingCamera* camera)
    : options_(options), camera_(camera) {
  THROW_CHECK(options_.Check());
  THROW_CHECK(camera_ != nullptr);
}

void MonocularInitializer::Reset() {
  reference_ = Frame();
  window_centers_.clear();
}

bool MonocularInitializer::SetReference(const Frame& frame) {
  THROW_CHECK(frame.features != nullptr);
  if (static_cast<int>(frame.features->size()) <= options_.min_features) {
    return false;
  }
  reference_ = frame;
  window_centers_.clear();
  for (const Keypoint& kp : frame.features->keypoints) {
    window_centers_.emplace_back(kp.u, kp.v);
  }
  return true;
}

InitializationAttempt MonocularInitializer::Process(const Frame& frame,
                                                    IdSource* ids) {
  THROW_CHECK(frame.features != nullptr);
  InitializationAttempt attempt;
  attempt.reference_matches.kind = "reference";
  const FrameFeatures& cur = *frame.features;
  if (!HasReference()) {
    attempt.reason = SetReference(frame) ? FailureReason::kNotInitialized
                                         : FailureReason::kTooFewFeatures;
    return attempt;
  }
  if (static_cast<int>(cur.size()) <= options_.min_features) {
    attempt.reason = FailureReason::kTooFewFeatures;
    return attempt;
  }

  const FrameFeatures& ref = *reference_.features;
  std::vector<int> ref_to_cur;
  const int num_matches = SearchForInitialization(
      ref.keypoints, ref.descriptors, cur.keypoints, cur.descriptors,
      options_.matching, &ref_to_cur, &window_centers_);
  attempt.reference_matches.other_frame_id = reference_.id;
  std::vector<PixelMatch> pixel_matches;
  std::vector<std::pair<int, int>> index_matches;
  for (int i = 0; i < static_cast<int>(ref_to_cur.size()); ++i) {
    const int c = ref_to_cur[i];
    if (c < 0) continue;
    attempt.reference_matches.pairs.emplace_back(c, i);
    const Keypoint& kr = ref.keypoints[i];
    const Keypoint& kc = cur.keypoints[c];
    pixel_matches.emplace_back(Eigen::Vector2d(kr.u, kr.v),
                               Eigen::Vector2d(kc.u, kc.v));
    index_matches.emplace_back(i, c);
  }
  std::sort(attempt.reference_matches.pairs.begin(),
            attempt.reference_matches.pairs.end());
  if (num_matches < options_.min_matches) {
    attempt.reason = FailureReason::kTooFewMatches;
    SetReference(frame);
    return attempt;
  }
  for (const auto& [i, c] : index_matches) {
    window_centers_[i] = Eigen::Vector2d(cur.keypoints[c].u, cur.keypoints[c].v);
  }

  if (IsStandby(pixel_matches, options_.standby_disparity_px)) {
    attempt.reason = FailureReason::kNoParallax;
    return attempt;
  }
  attempt.two_view =
      InitializeTwoView(pixel_matches, camera_->K(), options_.two_view);
  const TwoViewResult& two_view = *attempt.two_view;
  if (!two_view.success) {
    attempt.reason = ReasonOf(two_view, camera_->K(), options_.two_view);
    if (two_view.model != TwoViewModel::kNone &&
        std::max(two_view.num_homography_inliers, two_view.num_fundamental_inliers) <
            options_.min_model_inliers) {
      SetReference(frame);
    }
    return attempt;
  }

  TwoViewReconstruction rec;
  rec.reference_id = reference_.id;
  rec.reference_timestamp = reference_.timestamp;
  rec.reference = reference_.features;
  rec.current_id = frame.id;
  rec.current_timestamp = frame.timestamp;
  rec.current = frame.features;
  rec.cam_from_world = two_view.cam_from_world;
  for (size_t k = 0; k < index_matches.size(); ++k) {
    if (!two_view.triangulated[k]) continue;
    rec.matches.push_back(index_matches[k]);
    rec.points.push_back(two_view.points3d[k]);
  }
  attempt.map = BuildInitialMap(rec, *camera_, options_, ids);
  if (!attempt.map) {
    attempt.reason = FailureReason::kNotInitialized;
    return attempt;
  }
  const Keyframe& kf = attempt.map->keyframe(frame.id);
  attempt.success = true;
  attempt.reason = FailureReason::kNone;
  attempt.reference_frame_id = reference_.id;
  attempt.cam_from_world = kf.cam_from_world;
  attempt.point_ids = kf.point_ids;
  Reset();
  return attempt;
}

}  // namespace slamdb
