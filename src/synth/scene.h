// A ray-cast synthetic world for testing monocular SLAM with exact ground
// truth: textured boxes (the room is a box seen from inside), rendered through
// the full camera model (pinhole + radtan distortion) with supersampling and
// mip-mapped bilinear texture lookup.
//
// World frame of the room scene: metres, z up, the floor at z = 0.
#pragma once

#include <Eigen/Core>
#include <array>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "geometry/camera.h"
#include "geometry/rigid3.h"

namespace slamdb {

// An oriented box. Face f = 2 * axis + side covers local coordinate
// axis = (side ? +1 : -1) * half_size[axis]; its texture's columns run along
// local axis (axis + 1) % 3 and rows along (axis + 2) % 3, one texel per
// `texel_size` metres from the face's minimum corner (texel centres at
// integer coordinates + 0.5, i.e. texel i covers [i, i+1) * texel_size).
struct SynthBox {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double yaw = 0;  // Rotation about world +z, radians.
  Eigen::Vector3d half_size = Eigen::Vector3d::Constant(0.5);
  bool inside = false;  // Seen from inside (a room) rather than outside.
  double texel_size = 0.004;
  std::array<cv::Mat, 6> textures;  // CV_8UC1, one per face, all required.
  std::array<float, 6> shade = {1, 1, 1, 1, 1, 1};  // Brightness factors.

  // Local (box) coordinates of a world point.
  Eigen::Vector3d ToLocal(const Eigen::Vector3d& world) const;
  Eigen::Vector3d ToWorld(const Eigen::Vector3d& local) const;
};

// Fills every face of `box` with its own procedural texture sized to the face.
void FillBoxTextures(uint64_t seed, SynthBox* box);

struct RayHit {
  double t = 0;  // Ray parameter: point = origin + t * direction.
  int box = -1;
  int face = -1;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // World.
  Eigen::Vector2d texel = Eigen::Vector2d::Zero();  // Texture coordinates.
};

class SynthScene {
 public:
  // Checks the box (positive sizes, a CV_8UC1 texture on every face) and
  // builds its texture pyramids.
  void AddBox(const SynthBox& box);

  // What CastRay computes from a ray's origin alone, once for all the rays
  // of an image (SceneRenderer::Render): the same values, so the same hits.
  struct RayOrigin {
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
    std::vector<Eigen::Vector3d> to_center;  // Per box: its centre - position.
    std::vector<double> distance2;           // |to_center|^2.
    std::vector<Eigen::Vector3d> local;      // position in box coordinates.
  };
  RayOrigin PrepareOrigin(const Eigen::Vector3d& origin) const;

  // The nearest surface hit with t > 0, if any. `direction` need not be unit.
  std::optional<RayHit> CastRay(const Eigen::Vector3d& origin,
                                const Eigen::Vector3d& direction) const;
  std::optional<RayHit> CastRay(const RayOrigin& origin,
                                const Eigen::Vector3d& direction) const;

  // Grey level (0..255) seen along a ray, using texture level `level` (0 =
  // full resolution); 0 where nothing is hit.
  float Shade(const RayHit& hit, int level) const;
  // Mip level for a surface sample of `footprint` metres (before tilt).
  int LevelFor(const RayHit& hit, const Eigen::Vector3d& direction,
               double footprint) const;

  // True when `p` is at least `margin` inside every inside-box and outside
  // every other box.
  bool IsFreeSpace(const Eigen::Vector3d& p, double margin) const;

  const std::vector<SynthBox>& boxes() const { return boxes_; }

 private:
  struct Prepared {
    Eigen::Matrix3d world_from_box;
    double radius_squared = 0;                     // Of the bounding sphere.
    std::array<std::vector<cv::Mat>, 6> pyramids;  // Per face, CV_8UC1.
  };
  std::vector<SynthBox> boxes_;
  std::vector<Prepared> prepared_;
};

// The standard scene: a closed 6 x 7 x 2.8 m room (floor, ceiling, four
// walls) with boxes, a column and a panel at different depths, every face
// with its own texture derived from `seed`.
SynthScene MakeRoomScene(uint64_t seed);

// A smooth camera path through the room scene, periodic with period 12 s:
// 0.6 m/s of sideways translation at t = 0 (parallax for initialization),
// a turn of +-75 degrees of yaw, gentle pitch and roll; it stays in free
// space at least 0.5 m from every surface. Returns world_from_cam (camera
// axes: x right, y down, z forward).
Rigid3d RoomCameraPose(double t);

// A loop through the room scene: the camera circles the room's centre at
// 0.8 m radius and 1.35 m height, looking outward (at the walls and boxes,
// 1.5-3.5 m away) with 6 degrees of downward pitch, one lap of 360 degrees
// every `period_s` seconds, starting at the point nearest the y = -3 wall.
// The translation is sideways to the view (parallax); a lap's end sees what
// its start saw, from the same place: a loop to close. world_from_cam.
Rigid3d RoomLoopPose(double t, double period_s);

struct RenderOptions {
  int supersampling = 2;  // Samples per pixel along each axis.
  bool Check() const { return supersampling >= 1 && supersampling <= 8; }
};

// Renders a scene through a camera. The per-sample rays (exact
// Camera::ImageToNormalized of each sub-pixel position, so distortion is
// rendered exactly) are computed once at construction. Not thread-safe to
// construct concurrently with Render; Render itself is const.
class SceneRenderer {
 public:
  SceneRenderer(const SynthScene* scene, const Camera& camera,
                const RenderOptions& options = {});

  // A CV_8UC1 image of camera.height x camera.width.
  cv::Mat Render(const Rigid3d& world_from_cam) const;

 private:
  const SynthScene* scene_;
  Camera camera_;
  RenderOptions options_;
  std::vector<Eigen::Vector2f> rays_;  // Normalized (x, y) per sample.
  std::vector<float> footprint_;  // Normalized size of a sample, per pixel.
};

}  // namespace slamdb
