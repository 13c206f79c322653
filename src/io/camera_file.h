// Reading camera calibrations. Supported files (auto-detected by content):
// - slamdb / ../shared/data camera.yaml: fx fy cx cy k1 k2 p1 p2 k3 width
//   height fps as top-level keys; with "model: kannala_brandt" a fisheye
//   camera of fx fy cx cy k1 k2 k3 k4 (all four required);
// - ORB-SLAM3 settings (OpenCV YAML, "%YAML:1.0"): Camera.fx ... or the v1.0
//   Camera1.fx ... keys, Camera.width/height (or Camera.w/h), Camera.fps;
//   Camera.type "PinHole", "Rectified" or "KannalaBrandt8" (fisheye, k1-k4);
//   TUM1.yaml / EuRoC.yaml work unchanged;
// - EuRoC sensor.yaml: intrinsics [fu fv cu cv], distortion_coefficients
//   [k1 k2 p1 p2], resolution [w h], rate_hz;
// - KITTI calib.txt: the P0 projection row (no distortion); the image size is
//   not in the file and comes from the first image.
//
// The detection is by content: a "P0:" line means KITTI, else the file is
// parsed as YAML and Camera1.fx / Camera.fx / File.version mean ORB-SLAM3,
// intrinsics means EuRoC, fx means slamdb. Non-pinhole EuRoC models are
// rejected. The result is
// checked with Camera::Validate() (size excepted when the file has none).
//
// Errors throw InputError with one line naming the file and the problem
// (missing key, non-numeric or NaN value, non-positive focal length, ...).
// The functions are thread-safe (no shared state).
#pragma once

#include <optional>
#include <string>

#include "geometry/camera.h"

namespace slamdb {

struct CameraFile {
  Camera camera;              // width/height 0 when the file has no size.
  std::optional<double> fps;  // When the file gives one.
  std::string format;         // "slamdb", "orbslam3", "euroc", "kitti".
};

CameraFile LoadCameraFile(const std::string& path);

// Writes the slamdb camera.yaml format (used by slamdb_synth/perturb), each
// `comment` line as "# line", numbers in their shortest exact form so that
// LoadCameraFile gives back the same values. Atomic (no half-written file).
// Requires a valid camera (size included) and a positive fps when given.
void WriteCameraYaml(const std::string& path, const Camera& camera,
                     std::optional<double> fps, const std::string& comment);

}  // namespace slamdb
