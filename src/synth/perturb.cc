#include "synth/perturb.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>

#include "io/camera_file.h"
#include "io/dataset.h"
#include "io/image.h"
#include "io/trajectory.h"
#include "io/video.h"
#include "synth/sequence_lookup.h"
#include "synth/texture.h"
#include "util/check.h"
#include "util/json.h"
#include "util/output_path.h"
#include "util/string_util.h"

namespace slamdb {

namespace {

struct KindInfo {
  PerturbKind kind;
  const char* name;
  const char* param_name;
  double default_param;
  double min_param;  // Allowed range; min_open excludes the minimum itself.
  bool min_open;
  double max_param;
};

constexpr KindInfo kKinds[] = {
    {PerturbKind::kStandby, "standby", "jitter_px", 0.3, 0, false, 5},
    {PerturbKind::kRotation, "rotation", "deg", 15, 0, true, 89},
    {PerturbKind::kBlur, "blur", "sigma_px", 6, 0, true, 100},
    {PerturbKind::kDark, "dark", "gain", 0.15, 0, false, 1},
    {PerturbKind::kNoise, "noise", "sigma", 25, 0, true, 255},
    {PerturbKind::kOcclusion, "occlusion", "fraction", 0.8, 0, true, 1},
    {PerturbKind::kObject, "object", "size", 0.35, 0, true, 1},
};

const KindInfo& Info(PerturbKind kind) {
  for (const KindInfo& k : kKinds) {
    if (k.kind == kind) return k;
  }
  THROW_CHECK_MSG(false, "unknown kind " << static_cast<int>(kind));
  return kKinds[0];
}

[[noreturn]] void SpecError(const std::string& text, const std::string& what) {
  throw InputError("perturbation spec '" + text + "': " + what);
}

// Splits on ':' keeping empty fields ("blur::3" has an empty FIRST).
std::vector<std::string> SplitColons(const std::string& s) {
  std::vector<std::string> out(1);
  for (char c : s) {
    if (c == ':') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

// Dark frames' sensor noise (grey levels).
constexpr double kDarkNoiseSigma = 2.0;
// The occluder's grey level.
constexpr uint8_t kOcclusionGrey = 118;

void WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  f.close();
  if (!f) throw InputError(path + ": cannot write");
}

std::string FormatParam(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

const char* PerturbKindName(PerturbKind kind) { return Info(kind).name; }

const char* PerturbParamName(PerturbKind kind) { return Info(kind).param_name; }

bool PerturbKindInserts(PerturbKind kind) {
  return kind == PerturbKind::kStandby || kind == PerturbKind::kRotation;
}

PerturbSpec ParsePerturbSpec(const std::string& text) {
  const std::vector<std::string> fields = SplitColons(text);
  if (fields.size() < 3 || fields.size() > 4) {
    SpecError(text, "expected KIND:FIRST:COUNT[:PARAM]");
  }
  PerturbSpec spec;
  spec.text = text;
  const KindInfo* info = nullptr;
  for (const KindInfo& k : kKinds) {
    if (fields[0] == k.name) info = &k;
  }
  if (!info) {
    SpecError(text, "unknown kind '" + fields[0] +
                        "' (standby, rotation, blur, dark, noise, occlusion, "
                        "object)");
  }
  spec.kind = info->kind;
  const std::optional<long long> first = ParseInt(fields[1]);
  if (!first || *first < 0 || *first > std::numeric_limits<int>::max()) {
    SpecError(text,
              "FIRST must be a non-negative integer (got '" + fields[1] + "')");
  }
  const std::optional<long long> count = ParseInt(fields[2]);
  if (!count || *count < 1 || *count > 1000000) {
    SpecError(text, "COUNT must be an integer from 1 to 1000000 (got '" +
                        fields[2] + "')");
  }
  spec.first = static_cast<int>(*first);
  spec.count = static_cast<int>(*count);
  spec.param = info->default_param;
  if (fields.size() == 4) {
    const std::optional<double> param = ParseFiniteDouble(fields[3]);
    if (!param) {
      SpecError(text, std::string(info->param_name) +
                          " must be a number (got '" + fields[3] + "')");
    }
    spec.param = *param;
  }
  const bool low = info->min_open ? spec.param <= info->min_param
                                  : spec.param < info->min_param;
  if (low || spec.param > info->max_param) {
    SpecError(text, std::string(info->param_name) + " must be in " +
                        (info->min_open ? "(" : "[") +
                        FormatParam(info->min_param) + ", " +
                        FormatParam(info->max_param) + "] (got " +
                        FormatParam(spec.param) + ")");
  }
  return spec;
}

void ValidatePerturbSpecs(const std::vector<PerturbSpec>& specs,
                          int num_frames) {
  for (size_t j = 0; j < specs.size(); ++j) {
    const PerturbSpec& b = specs[j];
    const long long last = static_cast<long long>(b.first) + b.count - 1;
    if (PerturbKindInserts(b.kind)) {
      if (b.first >= num_frames) {
        SpecError(b.text, "inserts before frame " + std::to_string(b.first) +
                              ", outside the sequence (" +
                              std::to_string(num_frames) + " frames, 0.." +
                              std::to_string(num_frames - 1) + ")");
      }
    } else if (last >= num_frames) {
      SpecError(b.text, "frames " + std::to_string(b.first) + ".." +
                            std::to_string(last) +
                            " are outside the sequence (" +
                            std::to_string(num_frames) + " frames, 0.." +
                            std::to_string(num_frames - 1) + ")");
    }
    for (size_t i = 0; i < j; ++i) {
      const PerturbSpec& a = specs[i];
      const bool a_ins = PerturbKindInserts(a.kind);
      const bool b_ins = PerturbKindInserts(b.kind);
      // An in-place range [first, first + count) overlaps an insertion
      // point F when first < F < first + count.
      auto inside = [](const PerturbSpec& range, int f) {
        return range.first < f && f < range.first + range.count;
      };
      bool overlap;
      if (a_ins && b_ins) {
        overlap = a.first == b.first;
      } else if (a_ins) {
        overlap = inside(b, a.first);
      } else if (b_ins) {
        overlap = inside(a, b.first);
      } else {
        overlap = a.first < b.first + b.count && b.first < a.first + a.count;
      }
      if (overlap) SpecError(b.text, "overlaps spec '" + a.text + "'");
    }
  }
}

double ShiftedTimestamp(double t, double shift) {
  return std::round((t + shift) * 1e6) / 1e6;
}

std::vector<PlannedFrame> PlanPerturbation(
    const std::vector<PerturbSpec>& specs,
    const std::vector<double>& input_timestamps, double period) {
  THROW_CHECK_GT(period, 0);
  const int n = static_cast<int>(input_timestamps.size());
  std::vector<int> insert_at(n, -1), in_place(n, -1);
  for (size_t s = 0; s < specs.size(); ++s) {
    const PerturbSpec& spec = specs[s];
    if (PerturbKindInserts(spec.kind)) {
      THROW_CHECK_LT(spec.first, n);
      insert_at[spec.first] = static_cast<int>(s);
    } else {
      THROW_CHECK_LE(spec.first + spec.count, n);
      for (int i = spec.first; i < spec.first + spec.count; ++i) {
        in_place[i] = static_cast<int>(s);
      }
    }
  }
  std::vector<PlannedFrame> plan;
  double shift = 0;
  for (int i = 0; i < n; ++i) {
    if (insert_at[i] >= 0) {
      const PerturbSpec& spec = specs[insert_at[i]];
      for (int k = 0; k < spec.count; ++k) {
        plan.push_back(
            {i, insert_at[i], k,
             ShiftedTimestamp(input_timestamps[i], shift + k * period)});
      }
      shift += spec.count * period;
    }
    PlannedFrame f;
    f.source_index = i;
    f.spec = in_place[i];
    f.step = in_place[i] >= 0 ? i - specs[in_place[i]].first : 0;
    f.timestamp = ShiftedTimestamp(input_timestamps[i], shift);
    plan.push_back(f);
  }
  return plan;
}

Eigen::Quaterniond RotationSegmentRotation(double deg, int step, int count) {
  THROW_CHECK_GE(step, 0);
  THROW_CHECK_LT(step, count);
  // Raised cosine over s = (k + 1) / (count + 1), scaled so that the
  // largest sampled step is exactly `deg` (even counts have no middle frame).
  auto profile = [count](int k) {
    return 0.5 * (1 - std::cos(2 * M_PI * (k + 1.0) / (count + 1.0)));
  };
  const double peak = std::max(profile((count - 1) / 2), profile(count / 2));
  const double angle = deg * M_PI / 180.0 * profile(step) / peak;
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()));
}

Eigen::Quaterniond StandbyJitterRotation(const RotationWarper& warper,
                                         double jitter_px, uint64_t seed) {
  THROW_CHECK_GE(jitter_px, 0);
  if (jitter_px == 0) return Eigen::Quaterniond::Identity();
  cv::RNG rng(MixSeed(seed, 0x5ba));
  Eigen::Vector3d axis(rng.gaussian(1), rng.gaussian(1), rng.gaussian(1));
  if (axis.norm() < 1e-6) axis = Eigen::Vector3d::UnitY();
  axis.normalize();
  // 5% below the bound: the grid maximum is within a fraction of a percent
  // of the maximum over all pixels.
  const double target = jitter_px * rng.uniform(0.3, 0.95);
  auto rotation = [&](double angle) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis));
  };
  // Pixel motion is close to linear in a small angle: scale a probe, then
  // shrink until the bound holds exactly.
  const double probe = 1e-4;
  const double probe_px = warper.MaxDisplacementPx(rotation(probe));
  THROW_CHECK(probe_px > 0 && std::isfinite(probe_px));
  double angle = probe * target / probe_px;
  while (warper.MaxDisplacementPx(rotation(angle)) > target) angle *= 0.98;
  return rotation(angle);
}

cv::Mat ApplyBlur(const cv::Mat& image, double sigma_px) {
  cv::Mat out;
  cv::GaussianBlur(image, out, cv::Size(0, 0), sigma_px, sigma_px,
                   cv::BORDER_REFLECT_101);
  return out;
}

namespace {
cv::Mat AffineWithNoise(const cv::Mat& image, double gain, double sigma,
                        uint64_t seed) {
  cv::Mat noise(image.size(), CV_32FC1);
  cv::RNG rng(MixSeed(seed, 0xda7));
  rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  cv::Mat f;
  image.convertTo(f, CV_32FC1, gain);
  f += noise;
  cv::Mat out;
  f.convertTo(out, CV_8UC1);  // Rounds and clips to 0..255.
  return out;
}
}  // namespace

cv::Mat ApplyDark(const cv::Mat& image, double gain, uint64_t seed) {
  return AffineWithNoise(image, gain, kDarkNoiseSigma, seed);
}

cv::Mat ApplyNoise(const cv::Mat& image, double sigma, uint64_t seed) {
  return AffineWithNoise(image, 1.0, sigma, seed);
}

cv::Mat ApplyOcclusion(const cv::Mat& image, double fraction) {
  cv::Mat out = image.clone();
  const int cols = std::clamp(
      static_cast<int>(std::lround(fraction * image.cols)), 0, image.cols);
  out.colRange(0, cols).setTo(cv::Scalar(kOcclusionGrey));
  return out;
}

cv::Mat ApplyObject(const cv::Mat& image, const cv::Mat& texture,
                    double progress) {
  THROW_CHECK_EQ(texture.type(), CV_8UC1);
  cv::Mat out = image.clone();
  const int s = texture.cols;
  const double cx = -s / 2.0 + (image.cols + s) * progress;
  const int x0 = static_cast<int>(std::lround(cx - s / 2.0));
  const int y0 = (image.rows - texture.rows) / 2;
  const cv::Rect target(x0, y0, s, texture.rows);
  const cv::Rect visible = target & cv::Rect(0, 0, image.cols, image.rows);
  if (visible.area() > 0) {
    texture(visible - target.tl()).copyTo(out(visible));
  }
  return out;
}

namespace {

// What was written for one output frame.
struct FrameOut {
  std::string image;  // Relative to the output folder.
  bool degraded = false;
  bool has_gt = false;
  double rotation_deg = -1;    // Inserted frames: angle to the source.
  double valid_fraction = -1;  // Rotation frames.
};

// Synthesizes or degrades output frames from their source images. The
// rotation warper (costly with distortion) and object textures are made on
// first use.
class FramePerturber {
 public:
  FramePerturber(const Camera& camera, uint64_t seed)
      : camera_(camera), seed_(seed) {}

  // `src_from_out` receives the synthetic rotation (identity for in-place
  // kinds), `valid_fraction` the warp's valid fraction for rotation frames.
  cv::Mat Perturb(const std::vector<PerturbSpec>& specs, const PlannedFrame& f,
                  const cv::Mat& source, Eigen::Quaterniond* src_from_out,
                  double* valid_fraction) {
    const PerturbSpec& spec = specs[f.spec];
    const uint64_t frame_seed =
        MixSeed(MixSeed(seed_, static_cast<uint64_t>(f.spec)), f.step);
    *src_from_out = Eigen::Quaterniond::Identity();
    switch (spec.kind) {
      case PerturbKind::kStandby:
        *src_from_out = StandbyJitterRotation(Warper(), spec.param, frame_seed);
        return Warper().Warp(source, *src_from_out, /*clamp_border=*/true);
      case PerturbKind::kRotation:
        *src_from_out = RotationSegmentRotation(spec.param, f.step, spec.count);
        return Warper().Warp(source, *src_from_out, false, valid_fraction);
      case PerturbKind::kBlur:
        return ApplyBlur(source, spec.param);
      case PerturbKind::kDark:
        return ApplyDark(source, spec.param, frame_seed);
      case PerturbKind::kNoise:
        return ApplyNoise(source, spec.param, frame_seed);
      case PerturbKind::kOcclusion:
        return ApplyOcclusion(source, spec.param);
      case PerturbKind::kObject: {
        cv::Mat& texture = object_textures_[f.spec];
        if (texture.empty()) {
          const int size = std::max(
              8, static_cast<int>(std::lround(spec.param * source.cols)));
          texture = MakeProceduralTexture(
              size, size, MixSeed(seed_, 1000 + static_cast<uint64_t>(f.spec)),
              6);
        }
        return ApplyObject(source, texture, (f.step + 0.5) / spec.count);
      }
    }
    THROW_CHECK_MSG(false, "unhandled kind");
    return {};
  }

 private:
  const RotationWarper& Warper() {
    if (!warper_) warper_ = std::make_unique<RotationWarper>(camera_);
    return *warper_;
  }

  Camera camera_;
  uint64_t seed_;
  std::unique_ptr<RotationWarper> warper_;
  std::map<int, cv::Mat> object_textures_;  // Per object spec.
};

void WritePerturbationsJson(const std::string& path,
                            const PerturbOptions& options, int input_frames,
                            double period,
                            const std::vector<PerturbSpec>& specs,
                            const std::vector<PlannedFrame>& plan,
                            const std::vector<FrameOut>& frames) {
  JsonWriter json;
  json.BeginObject();
  json.Field("input", options.input_dir);
  json.Field("input_frames", input_frames);
  json.Field("output_frames", plan.size());
  json.Field("seed", static_cast<unsigned long long>(options.seed));
  json.Field("frame_period_s", period);
  json.Key("specs").BeginArray();
  for (const PerturbSpec& s : specs) json.Value(s.text);
  json.EndArray();
  json.Key("segments").BeginArray();
  for (size_t s = 0; s < specs.size(); ++s) {
    int first = -1, count = 0;
    double min_valid = 1, max_deg = 0;
    for (size_t k = 0; k < plan.size(); ++k) {
      if (plan[k].spec != static_cast<int>(s)) continue;
      if (first < 0) first = static_cast<int>(k);
      ++count;
      if (frames[k].valid_fraction >= 0) {
        min_valid = std::min(min_valid, frames[k].valid_fraction);
      }
      max_deg = std::max(max_deg, frames[k].rotation_deg);
    }
    const PerturbSpec& spec = specs[s];
    json.BeginObject();
    json.Field("kind", PerturbKindName(spec.kind));
    json.Field("spec", spec.text);
    json.Field("inserted", PerturbKindInserts(spec.kind));
    json.Field("source_first", spec.first);
    json.Field("output_first", first);
    json.Field("output_count", count);
    json.Key("params").BeginObject();
    json.Field(PerturbParamName(spec.kind), spec.param);
    json.EndObject();
    if (PerturbKindInserts(spec.kind)) json.Field("max_rotation_deg", max_deg);
    if (spec.kind == PerturbKind::kRotation) {
      json.Field("min_valid_fraction", min_valid);
    }
    json.EndObject();
  }
  json.EndArray();
  json.Key("frames").BeginArray();
  for (size_t k = 0; k < plan.size(); ++k) {
    const PlannedFrame& f = plan[k];
    const FrameOut& fo = frames[k];
    json.BeginObject();
    json.Field("output_index", k);
    json.Field("source_index", f.source_index);
    json.Field("kind",
               f.spec < 0 ? "none" : PerturbKindName(specs[f.spec].kind));
    json.Field("degraded", fo.degraded);
    json.Field("timestamp", f.timestamp);
    json.Field("image", fo.image);
    json.Field("has_groundtruth", fo.has_gt);
    if (fo.rotation_deg >= 0) json.Field("rotation_deg", fo.rotation_deg);
    if (fo.valid_fraction >= 0) json.Field("valid_fraction", fo.valid_fraction);
    json.EndObject();
  }
  json.EndArray();
  json.EndObject();
  WriteTextFile(path, json.str() + "\n");
}

std::string PerturbReadme(const PerturbOptions& options, int input_frames,
                          const std::vector<PerturbSpec>& specs,
                          const PerturbResult& result) {
  std::ostringstream s;
  s << "Perturbed copy of " << options.input_dir
    << " made by slamdb_perturb: " << input_frames << " input frames -> "
    << result.output_frames << " frames, " << result.degraded_frames
    << " of them degraded or synthesized.\n";
  for (const PerturbSpec& spec : specs) {
    s << "  " << spec.text << " (" << PerturbKindName(spec.kind) << ", "
      << PerturbParamName(spec.kind) << " " << spec.param << ")\n";
  }
  s << "Untouched frames are the input files byte for byte; others are PNG. "
       "perturbations.json maps every output frame to its source.\n"
    << "Ground truth: the input's rows shifted by the inserted duration; "
       "inserted frames have the source pose composed with their rotation.\n"
    << "Made by: " << options.command_line << "\n";
  return s.str();
}

}  // namespace

PerturbResult PerturbSequence(const PerturbOptions& options,
                              const ProgressCallback& progress) {
  THROW_CHECK(options.Check());
  std::vector<PerturbSpec> specs;
  for (const std::string& text : options.specs) {
    specs.push_back(ParsePerturbSpec(text));
  }
  const Dataset dataset = OpenDataset(options.input_dir);
  if (!dataset.camera) {
    throw InputError(options.input_dir +
                     ": no camera calibration (camera.yaml) found");
  }
  int n = static_cast<int>(dataset.frames.size());
  if (options.max_frames > 0) n = std::min(n, options.max_frames);
  if (n < 1) throw InputError(options.input_dir + ": no frames");
  ValidatePerturbSpecs(specs, n);

  std::vector<double> times(n);
  for (int i = 0; i < n; ++i) times[i] = dataset.frames[i].timestamp;
  const double period =
      FramePeriod(times, dataset.camera->fps, options.input_dir);
  const std::vector<PlannedFrame> plan = PlanPerturbation(specs, times, period);
  for (size_t k = 1; k < plan.size(); ++k) {
    if (!(plan[k].timestamp > plan[k - 1].timestamp)) {
      throw InputError(options.input_dir +
                       ": input timestamps closer than 1 microsecond");
    }
  }
  const double tolerance = GroundTruthTolerance(period);
  const GroundTruthLookup gt_in(dataset.groundtruth_path,
                                times[n - 1] + period / 2, tolerance);

  // The camera (its size from the first image when the calibration has none).
  Camera camera = dataset.camera->camera;
  FrameReader reader;  // Image files and video frames ("FILE#N").
  auto read_grey = [&](int index) {
    const std::string path = dataset.ImagePath(index);
    cv::Mat grey;
    std::string error;
    if (!reader.Read(path, &grey, &error)) {
      throw InputError(path + ": " + error);
    }
    if (camera.width == 0 && camera.height == 0) {
      camera.width = grey.cols;
      camera.height = grey.rows;
    }
    if (grey.cols != camera.width || grey.rows != camera.height) {
      throw InputError(path + ": image is " + std::to_string(grey.cols) + "x" +
                       std::to_string(grey.rows) + " but the camera is " +
                       std::to_string(camera.width) + "x" +
                       std::to_string(camera.height));
    }
    return grey;
  };
  if (camera.width == 0 || camera.height == 0) read_grey(0);
  const std::string camera_problem = camera.Validate();
  if (!camera_problem.empty()) {
    throw InputError(dataset.camera_path + ": " + camera_problem);
  }

  ScopedOutput out(options.output_dir, ScopedOutput::Kind::kDirectory,
                   options.overwrite);
  const std::string dir = out.temp_path();
  CreateImagesFolder(dir);

  FramePerturber perturber(camera, options.seed);
  std::vector<FrameOut> frames_out(plan.size());
  std::vector<StampedPose> gt_out;
  // The last source frame read, for the output frames that share it (the
  // rotation frames inserted before a frame, and the frame itself when it
  // is a video's and has to be decoded too).
  int cached_index = -1;
  cv::Mat cached;
  auto source_grey = [&](int index) -> const cv::Mat& {
    if (cached_index != index) {
      cached = read_grey(index);
      cached_index = index;
    }
    return cached;
  };
  PerturbResult result;
  result.input_frames = n;
  result.output_frames = static_cast<int>(plan.size());
  for (size_t k = 0; k < plan.size(); ++k) {
    const PlannedFrame& f = plan[k];
    FrameOut& fo = frames_out[k];
    const bool inserted = f.spec >= 0 && PerturbKindInserts(specs[f.spec].kind);
    char name[32];
    if (f.spec < 0 && IsVideoFramePath(dataset.ImagePath(f.source_index))) {
      // Untouched video frame: decoded, as a PNG.
      std::snprintf(name, sizeof(name), "images/%06zu.png", k);
      fo.image = name;
      if (!cv::imwrite(JoinPath(dir, fo.image), source_grey(f.source_index))) {
        throw InputError(JoinPath(options.output_dir, fo.image) + ": cannot write");
      }
    } else if (f.spec < 0) {
      // Untouched: the input file byte for byte.
      const std::string src = dataset.ImagePath(f.source_index);
      std::string ext =
          ToLower(std::filesystem::path(src).extension().string());
      if (ext.empty()) ext = ".png";
      std::snprintf(name, sizeof(name), "images/%06zu", k);
      fo.image = name + ext;
      std::error_code ec;
      std::filesystem::copy_file(src, JoinPath(dir, fo.image), ec);
      if (ec) throw InputError(src + ": cannot copy: " + ec.message());
    } else {
      Eigen::Quaterniond src_from_out;
      const cv::Mat image = perturber.Perturb(specs, f, source_grey(f.source_index), &src_from_out,
                                              &fo.valid_fraction);
      fo.degraded = true;
      ++result.degraded_frames;
      if (inserted) {
        fo.rotation_deg =
            Eigen::AngleAxisd(src_from_out).angle() * 180.0 / M_PI;
        if (const StampedPose* src = gt_in.Find(times[f.source_index])) {
          StampedPose p;
          p.timestamp = f.timestamp;
          p.world_from_cam = src->world_from_cam *
                             Rigid3d(src_from_out, Eigen::Vector3d::Zero());
          gt_out.push_back(p);
          fo.has_gt = true;
        }
      }
      std::snprintf(name, sizeof(name), "images/%06zu.png", k);
      fo.image = name;
      const std::string path = JoinPath(dir, fo.image);
      if (!cv::imwrite(path, image)) throw InputError(path + ": cannot write");
    }
    if (!inserted) fo.has_gt = gt_in.Find(times[f.source_index]) != nullptr;
    if (progress) progress(static_cast<int>(k) + 1, result.output_frames);
  }

  // Every input row, shifted like the input frames at or before it (within
  // the tolerance), so rows of untouched frames land on their new stamps.
  std::vector<std::pair<double, double>> shift_from;  // (input time, shift)
  for (const PlannedFrame& f : plan) {
    if (f.spec >= 0 && PerturbKindInserts(specs[f.spec].kind)) continue;
    shift_from.emplace_back(times[f.source_index] - tolerance,
                            f.timestamp - times[f.source_index]);
  }
  for (const StampedPose& p : gt_in.rows()) {
    auto it =
        std::upper_bound(shift_from.begin(), shift_from.end(), p.timestamp,
                         [](double t, const std::pair<double, double>& e) {
                           return t < e.first;
                         });
    const double shift = it == shift_from.begin() ? 0 : std::prev(it)->second;
    StampedPose q = p;
    q.timestamp = ShiftedTimestamp(p.timestamp, shift);
    gt_out.push_back(q);
  }
  std::stable_sort(gt_out.begin(), gt_out.end(),
                   [](const StampedPose& a, const StampedPose& b) {
                     return a.timestamp < b.timestamp;
                   });

  std::ostringstream rgb;
  rgb << "# slamdb_perturb of " << options.input_dir
      << ": timestamp filename\n";
  for (size_t k = 0; k < plan.size(); ++k) {
    char line[96];
    std::snprintf(line, sizeof(line), "%.6f %s\n", plan[k].timestamp,
                  frames_out[k].image.c_str());
    rgb << line;
  }
  WriteTextFile(JoinPath(dir, "rgb.txt"), rgb.str());
  WriteCameraYaml(
      JoinPath(dir, "camera.yaml"), camera,
      dataset.camera->fps ? *dataset.camera->fps : 1.0 / period,
      "camera of " + options.input_dir + " (unchanged by slamdb_perturb)");
  if (!gt_in.empty()) {
    WriteTumTrajectory(JoinPath(dir, "groundtruth.txt"), gt_out,
                       "ground truth of " + options.input_dir +
                           ", shifted past inserted frames; inserted frames: "
                           "source pose composed with the synthetic rotation");
  }
  WritePerturbationsJson(JoinPath(dir, "perturbations.json"), options, n,
                         period, specs, plan, frames_out);
  WriteTextFile(JoinPath(dir, "README.txt"),
                PerturbReadme(options, n, specs, result));
  out.Commit();
  return result;
}

}  // namespace slamdb
