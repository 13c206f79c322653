#include "synth/compose.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "io/camera_file.h"
#include "io/dataset.h"
#include "io/image.h"
#include "io/trajectory.h"
#include "io/video.h"
#include "synth/sequence_lookup.h"
#include "util/check.h"
#include "util/json.h"
#include "util/output_path.h"
#include "util/string_util.h"

namespace slamdb {

namespace {

constexpr char kRangeForm[] = "expected A:B (inclusive 0-based frame indices)";

[[noreturn]] void RangeError(const std::string& text, const std::string& what) {
  throw InputError("range '" + text + "': " + what);
}

// Splits on `sep` keeping empty fields ("0:3," has an empty last field).
std::vector<std::string> SplitKeepingEmpty(const std::string& s, char sep) {
  std::vector<std::string> out(1);
  for (char c : s) {
    if (c == sep) {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

// One field of a range: a non-negative int, else a RangeError naming it.
int ParseFrameIndex(const std::string& range, const char* name,
                    const std::string& field) {
  const std::optional<long long> v = ParseInt(field);
  if (!v || *v < 0 || *v > std::numeric_limits<int>::max()) {
    RangeError(range, std::string(name) +
                          " must be a non-negative frame index (got '" +
                          field + "')");
  }
  return static_cast<int>(*v);
}

void WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  f.close();
  if (!f) throw InputError(path + ": cannot write");
}

// The input's camera, its size from `first_image` when the calibration has
// none; throws InputError naming the file when it is not valid.
Camera InputCamera(const Dataset& dataset, const std::string& first_image) {
  Camera camera = dataset.camera->camera;
  if (camera.width == 0 || camera.height == 0) {
    cv::Mat grey;
    std::string error;
    FrameReader reader;
    if (!reader.Read(first_image, &grey, &error)) {
      throw InputError(first_image + ": " + error);
    }
    camera.width = grey.cols;
    camera.height = grey.rows;
  }
  const std::string problem = camera.Validate();
  if (!problem.empty()) throw InputError(dataset.camera_path + ": " + problem);
  return camera;
}

// Makes `dst` the same bytes as `src`: a hard link when possible, else a
// copy. Returns whether it linked; throws InputError naming `src` when
// neither works.
bool LinkOrCopy(const std::string& src, const std::string& dst) {
  std::error_code ec;
  std::filesystem::create_hard_link(src, dst, ec);
  if (!ec) return true;
  ec.clear();
  std::filesystem::copy_file(src, dst, ec);
  if (ec) throw InputError(src + ": cannot copy to " + dst + ": " + ec.message());
  return false;
}

// What was written for one output frame.
struct FrameOut {
  std::string image;  // Relative to the output folder.
  bool has_gt = false;
};

// Links or copies every planned frame's image into DIR/images (as
// images/%06d.EXT, EXT the source's lowercased extension, .png when none),
// and collects the ground-truth rows of the frames whose source has one.
void WriteFrames(const Dataset& dataset, const std::vector<ComposedFrame>& plan,
                 const GroundTruthLookup& gt_in, const std::string& dir,
                 const ProgressCallback& progress,
                 std::vector<FrameOut>* frames_out,
                 std::vector<StampedPose>* gt_out, ComposeResult* result) {
  frames_out->assign(plan.size(), FrameOut());
  gt_out->clear();
  FrameReader reader;  // Video frames ("FILE#N") are decoded.
  for (size_t k = 0; k < plan.size(); ++k) {
    const ComposedFrame& f = plan[k];
    FrameOut& fo = (*frames_out)[k];
    const std::string src = dataset.ImagePath(f.source_index);
    const bool video = IsVideoFramePath(src);
    std::string ext = video ? std::string(".png")
                            : ToLower(std::filesystem::path(src).extension().string());
    if (ext.empty()) ext = ".png";
    char name[32];
    std::snprintf(name, sizeof(name), "images/%06zu", k);
    fo.image = name + ext;
    if (video) {
      cv::Mat grey;
      std::string error;
      if (!reader.Read(src, &grey, &error)) throw InputError(src + ": " + error);
      if (!cv::imwrite(JoinPath(dir, fo.image), grey)) {
        throw InputError(JoinPath(dir, fo.image) + ": cannot write");
      }
      ++result->decoded_frames;
    } else if (LinkOrCopy(src, JoinPath(dir, fo.image))) {
      ++result->linked_images;
    } else {
      ++result->copied_images;
    }
    const double source_time = dataset.frames[f.source_index].timestamp;
    if (const StampedPose* pose = gt_in.Find(source_time)) {
      gt_out->push_back({f.timestamp, pose->world_from_cam});
      fo.has_gt = true;
    }
    if (progress) progress(static_cast<int>(k) + 1, result->output_frames);
  }
  result->groundtruth_rows = static_cast<int>(gt_out->size());
}

void WriteRgbTxt(const std::string& path, const ComposeOptions& options,
                 const std::vector<ComposedFrame>& plan,
                 const std::vector<FrameOut>& frames) {
  std::ostringstream rgb;
  rgb << "# slamdb_compose of " << options.input_dir << " (ranges "
      << options.ranges << "): timestamp filename\n";
  for (size_t k = 0; k < plan.size(); ++k) {
    char stamp[64];
    std::snprintf(stamp, sizeof(stamp), "%.6f ", plan[k].timestamp);
    rgb << stamp << frames[k].image << "\n";
  }
  WriteTextFile(path, rgb.str());
}

void WriteCompositionJson(const std::string& path,
                          const ComposeOptions& options, const Dataset& dataset,
                          int input_frames, double period,
                          const std::vector<ComposeRange>& ranges,
                          const std::vector<ComposedFrame>& plan,
                          const std::vector<FrameOut>& frames,
                          const ComposeResult& result) {
  JsonWriter json;
  json.BeginObject();
  json.Field("input", options.input_dir);
  json.Field("input_frames", input_frames);
  json.Field("output_frames", plan.size());
  json.Field("frame_period_s", period);
  json.Field("groundtruth_rows", result.groundtruth_rows);
  json.Key("ranges").BeginArray();
  int output_first = 0;
  for (const ComposeRange& r : ranges) {
    json.BeginObject();
    json.Field("range", r.text);
    json.Field("source_first", r.first);
    json.Field("source_last", r.last);
    json.Field("backward", r.backward());
    json.Field("output_first", output_first);
    json.Field("output_count", r.size());
    json.EndObject();
    output_first += r.size();
  }
  json.EndArray();
  json.Key("frames").BeginArray();
  for (size_t k = 0; k < plan.size(); ++k) {
    const ComposedFrame& f = plan[k];
    json.BeginObject();
    json.Field("output_index", k);
    json.Field("source_index", f.source_index);
    json.Field("range", f.range);
    json.Field("timestamp", f.timestamp);
    json.Field("source_timestamp", dataset.frames[f.source_index].timestamp);
    json.Field("image", frames[k].image);
    json.Field("source_image", dataset.frames[f.source_index].image_path);
    json.Field("has_groundtruth", frames[k].has_gt);
    json.EndObject();
  }
  json.EndArray();
  json.EndObject();
  WriteTextFile(path, json.str() + "\n");
}

std::string ComposeReadme(const ComposeOptions& options,
                          const std::vector<ComposeRange>& ranges,
                          const ComposeResult& result, bool has_gt) {
  std::ostringstream s;
  s << "Composed from " << options.input_dir << " by slamdb_compose: "
    << result.output_frames << " frames from " << result.input_frames
    << " input frames in " << result.ranges << " ranges, played in order:\n";
  for (const ComposeRange& r : ranges) {
    s << "  " << r.text << " (input frames " << r.first << ".." << r.last
      << (r.backward() ? ", backward" : "") << ", " << r.size()
      << " frames)\n";
  }
  s << "Output frame k is at t0 + k * period (t0 the first input timestamp). "
       "Images are the input files byte for byte ("
    << result.linked_images << " hard links, " << result.copied_images
    << " copies: do not edit them in place"
    << (result.decoded_frames > 0
            ? "; " + std::to_string(result.decoded_frames) + " video frames decoded to PNG"
            : std::string())
    << "). composition.json maps every output frame to its source frame.\n";
  if (has_gt) {
    s << "Ground truth: the source frame's pose at the output timestamp; "
      << result.groundtruth_rows << " of " << result.output_frames
      << " frames have one.\n";
  } else {
    s << "Ground truth: none (the input has none).\n";
  }
  s << "Ranges: " << options.ranges << "\n"
    << "Made by: " << options.command_line << "\n";
  return s.str();
}

}  // namespace

std::vector<ComposeRange> ParseComposeRanges(const std::string& text) {
  if (Trim(text).empty()) {
    throw InputError("ranges '" + text + "': no range given, " + kRangeForm +
                     "[,C:D...]");
  }
  std::vector<ComposeRange> ranges;
  for (const std::string& entry : SplitKeepingEmpty(text, ',')) {
    const std::string field = Trim(entry);
    if (field.empty()) {
      throw InputError("ranges '" + text + "': empty range, " + kRangeForm +
                       "[,C:D...]");
    }
    const std::vector<std::string> ab = SplitKeepingEmpty(field, ':');
    if (ab.size() != 2) RangeError(field, kRangeForm);
    ComposeRange range;
    range.text = field;
    range.first = ParseFrameIndex(field, "A", ab[0]);
    range.last = ParseFrameIndex(field, "B", ab[1]);
    ranges.push_back(range);
  }
  return ranges;
}

void ValidateComposeRanges(const std::vector<ComposeRange>& ranges,
                           int num_frames) {
  for (const ComposeRange& r : ranges) {
    const int top = std::max(r.first, r.last);
    if (top >= num_frames) {
      RangeError(r.text, "frame " + std::to_string(top) +
                             " is outside the sequence (" +
                             std::to_string(num_frames) + " frames, 0.." +
                             std::to_string(num_frames - 1) + ")");
    }
  }
}

std::vector<ComposedFrame> PlanComposition(
    const std::vector<ComposeRange>& ranges, double t0, double period) {
  THROW_CHECK_GT(period, 0);
  std::vector<ComposedFrame> plan;
  for (size_t r = 0; r < ranges.size(); ++r) {
    const ComposeRange& range = ranges[r];
    const int step = range.backward() ? -1 : 1;
    for (int j = 0; j < range.size(); ++j) {
      ComposedFrame f;
      f.source_index = range.first + j * step;
      f.range = static_cast<int>(r);
      const double k = static_cast<double>(plan.size());
      f.timestamp = std::round((t0 + k * period) * 1e6) / 1e6;
      plan.push_back(f);
    }
  }
  return plan;
}

ComposeResult ComposeSequence(const ComposeOptions& options,
                              const ProgressCallback& progress) {
  THROW_CHECK(options.Check());
  const std::vector<ComposeRange> ranges = ParseComposeRanges(options.ranges);
  const Dataset dataset = OpenDataset(options.input_dir);
  if (!dataset.camera) {
    throw InputError(options.input_dir +
                     ": no camera calibration (camera.yaml) found");
  }
  const int n = static_cast<int>(dataset.frames.size());
  ValidateComposeRanges(ranges, n);
  std::vector<double> times(n);
  for (int i = 0; i < n; ++i) times[i] = dataset.frames[i].timestamp;
  const double period =
      FramePeriod(times, dataset.camera->fps, options.input_dir);
  const std::vector<ComposedFrame> plan =
      PlanComposition(ranges, times[0], period);
  for (size_t k = 1; k < plan.size(); ++k) {
    if (!(plan[k].timestamp > plan[k - 1].timestamp)) {
      throw InputError(options.input_dir +
                       ": frame period below 1 microsecond");
    }
  }
  const GroundTruthLookup gt_in(dataset.groundtruth_path,
                                times[n - 1] + period / 2,
                                GroundTruthTolerance(period));
  const Camera camera =
      InputCamera(dataset, dataset.ImagePath(plan[0].source_index));

  ScopedOutput out(options.output_dir, ScopedOutput::Kind::kDirectory,
                   options.overwrite);
  const std::string dir = out.temp_path();
  CreateImagesFolder(dir);
  ComposeResult result;
  result.input_frames = n;
  result.output_frames = static_cast<int>(plan.size());
  result.ranges = static_cast<int>(ranges.size());
  std::vector<FrameOut> frames_out;
  std::vector<StampedPose> gt_out;
  WriteFrames(dataset, plan, gt_in, dir, progress, &frames_out, &gt_out,
              &result);
  WriteRgbTxt(JoinPath(dir, "rgb.txt"), options, plan, frames_out);
  WriteCameraYaml(
      JoinPath(dir, "camera.yaml"), camera,
      dataset.camera->fps ? *dataset.camera->fps : 1.0 / period,
      "camera of " + options.input_dir + " (unchanged by slamdb_compose)");
  const bool has_gt = !dataset.groundtruth_path.empty();
  if (has_gt) {
    WriteTumTrajectory(JoinPath(dir, "groundtruth.txt"), gt_out,
                       "ground truth of " + options.input_dir +
                           ": each output frame's source frame pose at the "
                           "output timestamp (slamdb_compose, ranges " +
                           options.ranges + ")");
  }
  WriteCompositionJson(JoinPath(dir, "composition.json"), options, dataset, n,
                       period, ranges, plan, frames_out, result);
  WriteTextFile(JoinPath(dir, "README.txt"),
                ComposeReadme(options, ranges, result, has_gt));
  out.Commit();
  return result;
}

}  // namespace slamdb
