#include "synth/synth_sequence.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <vector>

#include "io/camera_file.h"
#include "io/trajectory.h"
#include "synth/scene.h"
#include "synth/sequence_lookup.h"
#include "util/check.h"
#include "util/output_path.h"

namespace slamdb {

std::string SynthSequenceOptions::Problem() const {
  std::ostringstream s;
  if (frames < 1) {
    s << "--frames must be at least 1 (got " << frames << ")";
  } else if (width < 16 || height < 16 || width > 8192 || height > 8192) {
    s << "image size must be 16..8192 pixels (got " << width << "x" << height
      << ")";
  } else if (!std::isfinite(fps) || fps <= 0 || fps > 1000) {
    s << "--fps must be in (0, 1000] (got " << fps << ")";
  } else if (!std::isfinite(loop_period_s) || loop_period_s < 1) {
    s << "--loop-period must be at least 1 s (got " << loop_period_s << ")";
  }
  return s.str();
}

bool SynthSequenceOptions::Check() const { return Problem().empty(); }

Camera SynthCamera(const SynthSequenceOptions& options) {
  Camera c;
  c.width = options.width;
  c.height = options.height;
  c.fx = c.fy = 0.8 * options.width;
  c.cx = 0.5 * (options.width - 1);
  c.cy = 0.5 * (options.height - 1);
  if (options.distortion) {
    c.k1 = -0.25;
    c.k2 = 0.06;
    c.p1 = 2e-4;
    c.p2 = -1e-4;
  }
  return c;
}

double SynthTimestamp(const SynthSequenceOptions& options, int i) {
  return std::round(i / options.fps * 1e6) / 1e6;
}

void WriteSynthSequence(const SynthSequenceOptions& options,
                        const std::string& out_dir, bool overwrite,
                        const std::string& command_line,
                        const ProgressCallback& progress) {
  if (!options.Check()) throw InputError(out_dir + ": " + options.Problem());
  ScopedOutput out(out_dir, ScopedOutput::Kind::kDirectory, overwrite);
  const std::string dir = out.temp_path();
  CreateImagesFolder(dir);
  const Camera camera = SynthCamera(options);
  const SynthScene scene = MakeRoomScene(options.seed);
  const SceneRenderer renderer(&scene, camera);

  std::ostringstream rgb;
  rgb << "# slamdb_synth room scene: timestamp filename\n";
  std::vector<StampedPose> poses;
  for (int i = 0; i < options.frames; ++i) {
    const double t = SynthTimestamp(options, i);
    StampedPose pose;
    pose.timestamp = t;
    pose.world_from_cam =
        options.loop ? RoomLoopPose(t, options.loop_period_s) : RoomCameraPose(t);
    const cv::Mat image = renderer.Render(pose.world_from_cam);
    char name[32];
    std::snprintf(name, sizeof(name), "images/%06d.png", i);
    const std::string path = JoinPath(dir, name);
    if (!cv::imwrite(path, image)) throw InputError(path + ": cannot write");
    char line[64];
    std::snprintf(line, sizeof(line), "%.6f %s\n", t, name);
    rgb << line;
    poses.push_back(pose);
    if (progress) progress(i + 1, options.frames);
  }

  auto write_text = [](const std::string& path, const std::string& text) {
    std::ofstream f(path, std::ios::binary);
    f << text;
    f.close();
    if (!f) throw InputError(path + ": cannot write");
  };
  write_text(JoinPath(dir, "rgb.txt"), rgb.str());
  WriteCameraYaml(JoinPath(dir, "camera.yaml"), camera, options.fps,
                  options.distortion
                      ? "slamdb_synth camera: pinhole with radtan distortion"
                      : "slamdb_synth camera: pinhole, no distortion");
  WriteTumTrajectory(JoinPath(dir, "groundtruth.txt"), poses,
                     "slamdb_synth exact camera-to-world poses (world: room, "
                     "metres, z up)");
  std::ostringstream readme;
  readme
      << "Synthetic sequence rendered by slamdb_synth: " << options.frames
      << " frames, " << options.width << "x" << options.height << " grey PNG, "
      << options.fps << " fps, "
      << (options.distortion ? "radtan lens distortion" : "no distortion")
      << ", texture seed " << options.seed << ".\n"
      << "Scene: a closed 6 x 7 x 2.8 m room (floor, ceiling, four walls) "
         "with boxes, a column, a panel and a slab at 1.5-5 m, every face "
         "with its own procedural texture; ray cast with 2x2 supersampling.\n"
      << (options.loop
              ? "Camera path: a loop, circling the room's centre at 0.8 m radius "
                "looking outward, one lap of 360 degrees every " +
                    std::to_string(options.loop_period_s) + " s.\n"
              : std::string("Camera path: smooth, periodic (12 s), sideways "
                            "translation from the first frame (parallax for "
                            "initialization), a turn of +-75 degrees of yaw, "
                            "gentle pitch and roll.\n"))
      << "Ground truth: exact camera-to-world poses (TUM format), the "
         "world is the room (metres, z up, floor at z = 0).\n"
      << "Made by: " << command_line << "\n";
  write_text(JoinPath(dir, "README.txt"), readme.str());
  out.Commit();
}

}  // namespace slamdb
