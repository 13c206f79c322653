// What every local-mapping step needs to know about the camera, the ORB
// pyramid and the covisibility graph, plus the small queries they share
// (ORB-SLAM's PredictScale, GetBestCovisibilityKeyFrames,
// ComputeSceneMedianDepth).
//
// Thread safety: MappingContext is an immutable value; the functions are pure.
#pragma once

#include <memory>
#include <optional>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "features/keypoint_grid.h"
#include "geometry/camera.h"
#include "scene/map.h"

namespace slamdb {

struct MappingContext {
  // Pinhole intrinsics of the undistorted keypoints.
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  // Per pyramid level l: scale_factor^l and its square (ORB-SLAM's sigma^2).
  std::vector<double> scale_factors = {1.0};
  std::vector<double> level_sigma2 = {1.0};
  double scale_factor = 1.0;
  // Bounds of the undistorted image (ORB-SLAM's mnMinX .. mnMaxY): where a
  // projected point can have a keypoint.
  double min_u = 0, max_u = 0, min_v = 0, max_v = 0;
  // Covisibility graph edges join keyframes sharing at least this many points
  // (ORB-SLAM's UpdateConnections threshold); a keyframe without such an edge
  // keeps its best neighbour.
  int min_covisibility_weight = 15;

  // From a camera with positive width and height and the pyramid's scale
  // factors (scale_factors[0] == 1, increasing). CheckError otherwise.
  static MappingContext Create(const Camera& camera,
                               const std::vector<double>& scale_factors,
                               int min_covisibility_weight = 15);

  int NumLevels() const { return static_cast<int>(scale_factors.size()); }
  // Octave clamped into [0, NumLevels() - 1].
  int ClampOctave(int octave) const;
  double ScaleOf(int octave) const { return scale_factors[ClampOctave(octave)]; }
  double Sigma2Of(int octave) const { return level_sigma2[ClampOctave(octave)]; }
  bool InImage(double u, double v) const {
    return u >= min_u && u < max_u && v >= min_v && v < max_v;
  }
  // The pyramid level at which `point` should be detected from `distance`
  // (ORB-SLAM's MapPoint::PredictScale), clamped to the pyramid.
  int PredictOctave(const MapPoint& point, double distance) const;
};

// Where a keyframe searches for a map point by projection (ORB-SLAM's
// checks in ORBmatcher::Fuse and SearchByProjection with a Sim(3)): the
// undistorted pixel and the predicted pyramid level of `point`, given `xc`,
// the point in the keyframe's camera frame, and `center`, the camera's
// centre in the point's world. nullopt when the point is behind the camera,
// outside the image, at a distance out of [min_distance_slack *
// min_distance, max_distance_slack * max_distance], or seen more than
// acos(min_view_cos) off its mean viewing direction.
struct SearchWindow {
  double u = 0, v = 0;
  int level = 0;
};
std::optional<SearchWindow> SearchWindowOf(const MapPoint& point, const Eigen::Vector3d& xc,
                                           const Eigen::Vector3d& center,
                                           const MappingContext& context,
                                           double min_distance_slack, double max_distance_slack,
                                           double min_view_cos);

// ORB-SLAM's GetBestCovisibilityKeyFrames: the keyframes sharing at least
// context.min_covisibility_weight points with `frame_id`, most shared first
// (ties by id), at most `max_count` (<= 0: all). When none reaches the
// weight, the single best one (if any) is returned.
std::vector<frame_t> CovisibleKeyframes(const Map& map, frame_t frame_id,
                                        int max_count,
                                        const MappingContext& context);

// The median depth of the points a keyframe observes (ORB-SLAM's
// ComputeSceneMedianDepth(2)); nullopt when it observes none.
std::optional<double> SceneMedianDepth(const Map& map, frame_t frame_id);

// The normalized image point (K^-1 (u, v, 1)) of an undistorted pixel.
Eigen::Vector2d PixelToNormalized(const Eigen::Matrix3d& K, double u, double v);

// Keypoint grids of keyframes, built on first use (a keyframe's features
// never change, so its grid never does). Thread safety: none.
class KeypointGridCache {
 public:
  // The grid over kf's keypoints. The reference stays valid until Erase of
  // that keyframe.
  const KeypointGrid& Get(const Keyframe& kf);
  void Erase(frame_t frame_id) { entries_.erase(frame_id); }

 private:
  struct Entry {
    std::shared_ptr<const FrameFeatures> features;
    KeypointGrid grid;
  };
  std::unordered_map<frame_t, Entry> entries_;
};

}  // namespace slamdb
