#include "app/self_calibration.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "app/config.h"
#include "app/map_loader.h"
#include "features/orb_extractor.h"
#include "util/check.h"

namespace slamdb {
namespace {

// The map's keyframes, points and observations as a refinement problem, in
// the detected (image) pixels.
IntrinsicsRefinementProblem ProblemOf(const Map& map) {
  IntrinsicsRefinementProblem problem;
  for (const auto& [id, kf] : map.keyframes()) problem.poses[id] = kf.cam_from_world;
  std::vector<point3d_t> ids;
  for (const auto& [id, p] : map.points()) ids.push_back(id);
  std::sort(ids.begin(), ids.end());
  for (point3d_t id : ids) {
    const MapPoint& p = map.point(id);
    problem.points[id] = p.position;
    for (const auto& [frame_id, kp_idx] : p.observations) {
      const Keypoint& kp = map.keyframe(frame_id).keypoints()[kp_idx];
      IntrinsicsObservation o;
      o.pose_id = frame_id;
      o.point_id = id;
      o.image_uv = Eigen::Vector2d(kp.raw_u, kp.raw_v);
      o.octave = kp.octave;
      problem.observations.push_back(o);
    }
  }
  return problem;
}

}  // namespace

RunCalibration CalibrateFromRun(const Database& db, std::optional<map_t> map_id,
                                IntrinsicsRefinementOptions options) {
  const SlamdbConfig config = RunConfigOf(db);
  const auto cameras = db.ReadCameras();
  if (cameras.empty()) throw InputError(db.path() + ": no camera row");
  if (cameras.size() > 1) {
    throw InputError(db.path() + ": " + std::to_string(cameras.size()) +
                     " cameras; calibration needs a run of one camera");
  }
  const std::vector<double> scales =
      PyramidScaleFactors(config.features.num_levels, config.features.scale_factor);
  // The map asked for, or the one with the most keyframes (ties: the lowest
  // id); only that one is loaded.
  const std::map<map_t, int> keyframes = KeyframesPerMap(db);
  std::optional<map_t> chosen;
  for (const auto& [id, n] : keyframes) {
    if (map_id ? id == *map_id : !chosen || n > keyframes.at(*chosen)) chosen = id;
  }
  if (!chosen) {
    throw InputError(db.path() + (map_id ? ": no map " + std::to_string(*map_id)
                                         : std::string(": the run made no map")));
  }
  const Map map = LoadMap(db, *chosen, scales);
  RunCalibration c;
  c.map_id = map.id();
  c.num_keyframes = map.NumKeyframes();
  c.num_points = map.NumPoints();
  c.given = cameras.front().second;
  options.scale_factor = config.features.scale_factor;
  c.result = RefineIntrinsics(ProblemOf(map), c.given, options);
  return c;
}

bool CameraConverged(const Camera& run, const Camera& refined, double tolerance) {
  const double half_diagonal = 0.5 * std::hypot(run.width, run.height);
  double largest = 0;
  for (int i = 0; i <= 8; ++i) {
    for (int j = 0; j <= 8; ++j) {
      const Eigen::Vector2d px(run.width * i / 8.0, run.height * j / 8.0);
      const Eigen::Vector2d moved = refined.NormalizedToImage(run.ImageToNormalized(px));
      largest = std::max(largest, (moved - px).norm());
    }
  }
  return largest < tolerance * half_diagonal;
}

}  // namespace slamdb
