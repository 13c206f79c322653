// COLMAP's sparse model files, sparse/N/{cameras,images,points3D}.{txt,bin},
// in COLMAP 3.8's exact formats (src/base/reconstruction.cc there), so
// `colmap model_analyzer`, `model_converter`, `mapper --input_path` and the
// GUI read slamdb's maps, and slamdb reads COLMAP's models back.
//
// Conventions (COLMAP's): an image's pose is cam_from_world, qvec = (w, x, y,
// z) and tvec, so a world point X is at R(qvec) X + tvec in the camera;
// pixel (0, 0) is the top-left corner of the top-left pixel; a point2D
// without a 3-D point has point3d_id kColmapInvalidPoint3dId (-1 in text).
//
// Thread safety: plain values and free functions.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace slamdb {

// COLMAP's camera models (COLMAP 3.8 src/base/camera_models.h).
struct ColmapCameraModelInfo {
  int id;
  const char* name;
  int num_params;
};
constexpr int kColmapSimplePinhole = 0;  // f, cx, cy
constexpr int kColmapPinhole = 1;        // fx, fy, cx, cy
constexpr int kColmapSimpleRadial = 2;   // f, cx, cy, k
constexpr int kColmapRadial = 3;         // f, cx, cy, k1, k2
constexpr int kColmapOpenCv = 4;         // fx, fy, cx, cy, k1, k2, p1, p2
constexpr int kColmapOpenCvFisheye = 5;  // fx, fy, cx, cy, k1, k2, k3, k4 (Kannala-Brandt)
constexpr int kColmapFullOpenCv = 6;     // ... p2, k3, k4, k5, k6 (rational)
// nullptr for an id or name COLMAP 3.8 does not know.
const ColmapCameraModelInfo* FindColmapCameraModel(int id);
const ColmapCameraModelInfo* FindColmapCameraModel(const std::string& name);

constexpr uint64_t kColmapInvalidPoint3dId = std::numeric_limits<uint64_t>::max();

struct ColmapCamera {
  uint32_t camera_id = 1;
  int model_id = kColmapPinhole;
  uint64_t width = 0;
  uint64_t height = 0;
  std::vector<double> params;  // In the model's order.
};

struct ColmapPoint2D {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
  uint64_t point3d_id = kColmapInvalidPoint3dId;
};

// A registered image (COLMAP's model files hold registered images only).
struct ColmapImage {
  uint32_t image_id = 0;
  Eigen::Vector4d qvec = Eigen::Vector4d(1, 0, 0, 0);  // cam_from_world (w, x, y, z).
  Eigen::Vector3d tvec = Eigen::Vector3d::Zero();
  uint32_t camera_id = 1;
  std::string name;
  std::vector<ColmapPoint2D> points2d;
};

struct ColmapTrackElement {
  uint32_t image_id = 0;
  uint32_t point2d_idx = 0;
};

struct ColmapPoint3D {
  uint64_t point3d_id = 0;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  std::array<uint8_t, 3> rgb = {0, 0, 0};
  double error = 0;  // Mean reprojection error of the track, pixels.
  std::vector<ColmapTrackElement> track;
};

// A sparse model. The writers write it in the order given; the readers
// return every list sorted by id.
struct ColmapModel {
  std::vector<ColmapCamera> cameras;
  std::vector<ColmapImage> images;
  std::vector<ColmapPoint3D> points3d;

  // Point2Ds linked to a 3-D point (COLMAP's "observations").
  int64_t NumObservations() const;
  // Empty when the model is one COLMAP accepts, else the first problem:
  // unknown camera model or wrong parameter count, repeated or zero ids, an
  // image of an unknown camera, a name COLMAP's text format cannot hold
  // (empty, with whitespace), a point2D linked to a missing point or not in
  // its track, a track element that does not link back.
  std::string Validate() const;
};

// Write DIR/cameras.txt, images.txt and points3D.txt (resp. the .bin files)
// as COLMAP 3.8 does: the same header lines, numbers with 17 significant
// digits (what COLMAP prints; exact round trip), quaternions normalized,
// little-endian binaries with uint64 counts. DIR must exist. A model that
// does not Validate() is a CheckError; a failed write an InputError naming
// the file.
void WriteColmapModelText(const ColmapModel& model, const std::string& dir);
void WriteColmapModelBinary(const ColmapModel& model, const std::string& dir);

// Read a model written by COLMAP or by the writers above. InputError naming
// the file and the line (text) or byte offset (binary) on malformed input.
ColmapModel ReadColmapModelText(const std::string& dir);
ColmapModel ReadColmapModelBinary(const std::string& dir);
// The binary files when DIR has all three, else the text files (COLMAP's
// own rule).
ColmapModel ReadColmapModel(const std::string& dir);

}  // namespace slamdb
