#include "io/camera_file.h"

#include <charconv>
#include <cmath>
#include <sstream>

#include "util/check.h"
#include "util/output_path.h"
#include "util/string_util.h"
#include "util/yaml.h"

namespace slamdb {

namespace {

// Reads a KITTI odometry calib.txt: "P0: p00 p01 ... p23" rows; the camera is
// P0 = K [I | t]. The image size is not in the file.
CameraFile LoadKittiCalib(const std::string& path, const std::string& text) {
  std::istringstream in(text);
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const std::string t = Trim(line);
    if (!StartsWith(t, "P0:")) continue;
    const std::vector<std::string> fields =
        SplitFields(std::string_view(t).substr(3), " \t\r");
    const std::string where = path + ":" + std::to_string(line_number) + ": P0";
    if (fields.size() != 12) {
      throw InputError(where +
                       ": expected 12 numbers (a 3x4 projection "
                       "matrix), got " +
                       std::to_string(fields.size()));
    }
    double p[12];
    for (int i = 0; i < 12; ++i) {
      const std::optional<double> v = ParseFiniteDouble(fields[i]);
      if (!v) {
        throw InputError(where + ": expected a number, got " +
                         QuoteForMessage(fields[i]));
      }
      p[i] = *v;
    }
    if (p[1] != 0 || p[4] != 0 || p[8] != 0 || p[9] != 0 || p[10] != 1) {
      throw InputError(where +
                       ": not of the form [fx 0 cx tx; 0 fy cy ty; "
                       "0 0 1 tz] (skewed or unnormalized projections are "
                       "not supported)");
    }
    CameraFile file;
    file.format = "kitti";
    file.camera.fx = p[0];
    file.camera.cx = p[2];
    file.camera.fy = p[5];
    file.camera.cy = p[6];
    return file;
  }
  throw InputError(path + ": no 'P0:' line (KITTI calib.txt)");
}

double GetOptionalOrZero(const YamlNode& root, const std::string& key) {
  return root.GetOptionalDouble(key).value_or(0.0);
}

// Old ORB-SLAM2/3 settings (Camera.fx ...) and ORB-SLAM3 v1.0 settings
// (File.version "1.0", Camera1.fx ...).
CameraFile LoadOrbSlam3(const YamlNode& root) {
  CameraFile file;
  file.format = "orbslam3";
  bool v1 = root.Has("Camera1.fx");
  if (const YamlNode* version = root.Find("File.version")) {
    if (version->AsString() != "1.0") {
      version->Fail("unsupported ORB-SLAM3 settings version " +
                    QuoteForMessage(version->AsString()) +
                    " (expected \"1.0\")");
    }
    v1 = true;
  }
  std::string type = "PinHole";
  if (const YamlNode* node = root.Find("Camera.type")) type = node->AsString();
  if (type != "PinHole" && type != "Rectified" && type != "KannalaBrandt8") {
    root.Get("Camera.type")
        .Fail("unknown camera type " + QuoteForMessage(type) +
              " (expected \"PinHole\" or \"KannalaBrandt8\")");
  }
  const std::string p = v1 ? "Camera1." : "Camera.";
  Camera& c = file.camera;
  c.fx = root.GetDouble(p + "fx");
  c.fy = root.GetDouble(p + "fy");
  c.cx = root.GetDouble(p + "cx");
  c.cy = root.GetDouble(p + "cy");
  if (type == "PinHole") {
    // ORB-SLAM3 requires k1 k2 p1 p2 for a pinhole camera; k3 is optional.
    c.k1 = root.GetDouble(p + "k1");
    c.k2 = root.GetDouble(p + "k2");
    c.p1 = root.GetDouble(p + "p1");
    c.p2 = root.GetDouble(p + "p2");
    c.k3 = GetOptionalOrZero(root, p + "k3");
  } else if (type == "KannalaBrandt8") {
    // ORB-SLAM3's KannalaBrandt8: the four fisheye coefficients, all needed.
    c.model = CameraModel::kKannalaBrandt;
    c.k1 = root.GetDouble(p + "k1");
    c.k2 = root.GetDouble(p + "k2");
    c.k3 = root.GetDouble(p + "k3");
    c.k4 = root.GetDouble(p + "k4");
  }
  // Camera.width/height, or the short Camera.w/h some settings files use.
  auto size_key = [&root](const char* key, const char* short_key) {
    return root.Has(key) || !root.Has(short_key) ? key : short_key;
  };
  const char* width_key = size_key("Camera.width", "Camera.w");
  const char* height_key = size_key("Camera.height", "Camera.h");
  if (root.Has(width_key) || root.Has(height_key)) {
    c.width = root.GetInt(width_key);
    c.height = root.GetInt(height_key);
  }
  file.fps = root.GetOptionalDouble("Camera.fps");
  return file;
}

// EuRoC MAV sensor.yaml of a camera.
CameraFile LoadEurocSensor(const YamlNode& root) {
  CameraFile file;
  file.format = "euroc";
  if (const YamlNode* model = root.Find("camera_model");
      model != nullptr && model->AsString() != "pinhole") {
    model->Fail("camera model " + QuoteForMessage(model->AsString()) +
                " is not supported (expected 'pinhole')");
  }
  if (const YamlNode* model = root.Find("distortion_model");
      model != nullptr && model->AsString() != "radial-tangential" &&
      model->AsString() != "radtan") {
    model->Fail("distortion model " + QuoteForMessage(model->AsString()) +
                " is not supported (expected 'radial-tangential')");
  }
  const YamlNode& intrinsics = root.Get("intrinsics");
  const std::vector<double> k = intrinsics.AsDoubleVector();
  if (k.size() != 4) {
    intrinsics.Fail("expected 4 numbers [fu, fv, cu, cv], got " +
                    std::to_string(k.size()));
  }
  Camera& c = file.camera;
  c.fx = k[0];
  c.fy = k[1];
  c.cx = k[2];
  c.cy = k[3];
  if (const YamlNode* d = root.Find("distortion_coefficients")) {
    const std::vector<double> v = d->AsDoubleVector();
    if (v.size() != 4 && v.size() != 5) {
      d->Fail("expected 4 or 5 numbers [k1, k2, p1, p2(, k3)], got " +
              std::to_string(v.size()));
    }
    c.k1 = v[0];
    c.k2 = v[1];
    c.p1 = v[2];
    c.p2 = v[3];
    if (v.size() == 5) c.k3 = v[4];
  }
  const YamlNode& resolution = root.Get("resolution");
  if (resolution.size() != 2) {
    resolution.Fail("expected [width, height]");
  }
  c.width = resolution[0].AsInt();
  c.height = resolution[1].AsInt();
  file.fps = root.GetOptionalDouble("rate_hz");
  return file;
}

CameraFile LoadSlamdbYaml(const YamlNode& root) {
  CameraFile file;
  file.format = "slamdb";
  Camera& c = file.camera;
  std::string model = "pinhole";
  if (const YamlNode* node = root.Find("model")) model = node->AsString();
  if (model != "pinhole" && model != "kannala_brandt") {
    root.Get("model").Fail("unknown camera model " + QuoteForMessage(model) +
                           " (expected pinhole or kannala_brandt)");
  }
  c.width = root.GetInt("width");
  c.height = root.GetInt("height");
  c.fx = root.GetDouble("fx");
  c.fy = root.GetDouble("fy");
  c.cx = root.GetDouble("cx");
  c.cy = root.GetDouble("cy");
  if (model == "kannala_brandt") {
    // The fisheye's four coefficients are all needed (0 is a value, not a
    // default: a missing one is a mistake); p1, p2 have no place.
    c.model = CameraModel::kKannalaBrandt;
    c.k1 = root.GetDouble("k1");
    c.k2 = root.GetDouble("k2");
    c.k3 = root.GetDouble("k3");
    c.k4 = root.GetDouble("k4");
    for (const char* key : {"p1", "p2"}) {
      if (root.Has(key)) root.Get(key).Fail(std::string(key) + " is not a kannala_brandt coefficient");
    }
  } else {
    c.k1 = GetOptionalOrZero(root, "k1");
    c.k2 = GetOptionalOrZero(root, "k2");
    c.p1 = GetOptionalOrZero(root, "p1");
    c.p2 = GetOptionalOrZero(root, "p2");
    c.k3 = GetOptionalOrZero(root, "k3");
    if (root.Has("k4")) root.Get("k4").Fail("k4 needs model: kannala_brandt");
  }
  file.fps = root.GetOptionalDouble("fps");
  return file;
}

bool HasKittiP0Line(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (StartsWith(Trim(line), "P0:")) return true;
  }
  return false;
}

// Shortest text that reads back as the same double.
std::string FormatDouble(double v) {
  char buf[64];
  const auto result = std::to_chars(buf, buf + sizeof(buf), v);
  THROW_CHECK(result.ec == std::errc());
  std::string s(buf, result.ptr);
  // Keep it a YAML float, as the shipped camera.yaml files do.
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

}  // namespace

CameraFile LoadCameraFile(const std::string& path) {
  const std::string text = ReadFileToString(path);
  CameraFile file;
  if (HasKittiP0Line(text)) {
    file = LoadKittiCalib(path, text);
  } else {
    const YamlNode root = ParseYaml(text, path);
    if (!root.IsMap()) {
      throw InputError(path +
                       ": not a camera file (expected 'key: value' "
                       "lines, got " +
                       (root.IsScalar() ? "a scalar" : "a sequence") + ")");
    }
    if (root.Has("Camera1.fx") || root.Has("Camera.fx") ||
        root.Has("File.version")) {
      file = LoadOrbSlam3(root);
    } else if (root.Has("intrinsics")) {
      file = LoadEurocSensor(root);
    } else if (root.Has("fx")) {
      file = LoadSlamdbYaml(root);
    } else {
      throw InputError(path +
                       ": not a camera file: no 'fx' (slamdb), "
                       "'Camera.fx'/'Camera1.fx' (ORB-SLAM3), 'intrinsics' "
                       "(EuRoC sensor.yaml) or 'P0:' (KITTI calib.txt)");
    }
  }
  // A file without a size is checked with a placeholder size; the caller
  // fills the size in (from the first image).
  Camera check = file.camera;
  if (check.width == 0 && check.height == 0) check.width = check.height = 1;
  const std::string problem = check.Validate();
  if (!problem.empty()) {
    throw InputError(path + ": invalid camera: " + problem);
  }
  if (file.fps && *file.fps <= 0) {
    throw InputError(path + ": invalid camera: fps must be positive (got " +
                     FormatDouble(*file.fps) + ")");
  }
  return file;
}

void WriteCameraYaml(const std::string& path, const Camera& camera,
                     std::optional<double> fps, const std::string& comment) {
  const std::string problem = camera.Validate();
  THROW_CHECK_MSG(problem.empty(), problem);
  THROW_CHECK(!fps || (std::isfinite(*fps) && *fps > 0));
  std::ostringstream s;
  std::istringstream comment_lines(comment);
  std::string line;
  while (std::getline(comment_lines, line)) s << "# " << line << "\n";
  if (camera.IsFisheye()) s << "model: kannala_brandt\n";
  s << "width: " << camera.width << "\n"
    << "height: " << camera.height << "\n"
    << "fx: " << FormatDouble(camera.fx) << "\n"
    << "fy: " << FormatDouble(camera.fy) << "\n"
    << "cx: " << FormatDouble(camera.cx) << "\n"
    << "cy: " << FormatDouble(camera.cy) << "\n"
    << "k1: " << FormatDouble(camera.k1) << "\n"
    << "k2: " << FormatDouble(camera.k2) << "\n";
  if (camera.IsFisheye()) {
    s << "k3: " << FormatDouble(camera.k3) << "\n"
      << "k4: " << FormatDouble(camera.k4) << "\n";
  } else {
    s << "p1: " << FormatDouble(camera.p1) << "\n"
      << "p2: " << FormatDouble(camera.p2) << "\n"
      << "k3: " << FormatDouble(camera.k3) << "\n";
  }
  if (fps) s << "fps: " << FormatDouble(*fps) << "\n";

  WriteFileAtomically(path, s.str());
}

}  // namespace slamdb
