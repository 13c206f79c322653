#include "app/colmap_check_tool.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "app/cli.h"
#include "app/config.h"
#include "db/colmap_database.h"
#include "db/database.h"
#include "export/colmap_check.h"
#include "io/video.h"
#include "export/colmap_export.h"
#include "export/colmap_model.h"
#include "util/check.h"
#include "util/json.h"
#include "util/output_path.h"
#include "util/string_util.h"
#include "util/subprocess.h"
#include "util/timer.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;

constexpr char kProgram[] = "slamdb_colmap_check";

// What the tool writes into WORK; --overwrite removes these and nothing else.
const char* const kWorkEntries[] = {"export",     "mapped",     "mapped_image_list.txt",
                                    "full",       "colmap.log", "check.json"};

// The calibrated camera stays fixed in COLMAP's bundle adjustments.
const std::vector<std::string> kFixedCameraFlags = {
    "--Mapper.ba_refine_focal_length",   "0", "--Mapper.ba_refine_principal_point", "0",
    "--Mapper.ba_refine_extra_params", "0"};

std::string WithoutTrailingSlashes(std::string path) {
  while (path.size() > 1 && path.back() == '/') path.pop_back();
  return path;
}

// `name` itself when it holds a slash, else the first match in PATH.
std::string FindExecutable(const std::string& name) {
  if (name.find('/') != std::string::npos) {
    if (IsRegularFile(name) && ::access(name.c_str(), X_OK) == 0) return name;
    throw InputError(name + ": no such executable (pass --colmap with COLMAP 3.8's binary)");
  }
  const char* path = std::getenv("PATH");
  for (const std::string& dir : SplitFields(path == nullptr ? "" : path, ":")) {
    const std::string candidate = dir + "/" + name;
    if (IsRegularFile(candidate) && ::access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  throw InputError(name + ": not found in PATH (install COLMAP 3.8 or pass --colmap PATH)");
}

// Runs COLMAP commands with their output appended to one log file.
class ColmapRunner {
 public:
  ColmapRunner(std::string colmap, std::string log_path)
      : colmap_(std::move(colmap)), log_path_(std::move(log_path)) {}

  const std::string& log_path() const { return log_path_; }

  // `colmap command args...`; throws InputError naming the log when COLMAP
  // cannot be started or does not exit with 0.
  void Run(const std::string& command, const std::vector<std::string>& args) const {
    std::vector<std::string> words = {colmap_, command};
    words.insert(words.end(), args.begin(), args.end());
    RunLoggedCommand(words, log_path_, "colmap " + command);
  }

 private:
  std::string colmap_;
  std::string log_path_;
};

void Progress(const std::string& message) { std::cerr << kProgram << ": " << message << "\n"; }

// WORK ready for the steps: made when missing; see the header for the rest.
void PrepareWork(const std::string& work, bool reuse, bool overwrite) {
  std::error_code ec;
  if (PathExists(work) && !IsDirectory(work)) throw InputError(work + ": exists and is not a folder");
  if (!PathExists(work)) {
    fs::create_directories(work, ec);
    if (ec) throw InputError(work + ": cannot make the folder: " + ec.message());
    return;
  }
  if (fs::is_empty(work, ec) || reuse) return;
  if (!overwrite) {
    throw InputError(work +
                     ": exists and is not empty (pass --reuse to keep its COLMAP results or "
                     "--overwrite to replace them)");
  }
  for (const char* entry : kWorkEntries) {
    fs::remove_all(fs::path(work) / entry, ec);
    if (ec) throw InputError(work + "/" + entry + ": cannot remove: " + ec.message());
  }
}

// --frames FIRST:LAST and --frame-step K: the frames COLMAP reconstructs and
// the check compares (every frame of the run by default).
struct FrameSelection {
  frame_t first = 0;
  frame_t last = std::numeric_limits<frame_t>::max();
  int step = 1;
};

// Parses --frames and --frame-step; throws UsageError.
FrameSelection ParseFrameSelection(const std::optional<std::string>& frames, int step) {
  FrameSelection selection;
  if (step < 1) throw UsageError("--frame-step must be >= 1");
  selection.step = step;
  if (frames) std::tie(selection.first, selection.last) = ParseIndexRange(*frames, "--frames");
  return selection;
}

// The frames of `frames` that `selection` keeps: ids FIRST..LAST, every
// step-th from FIRST.
std::vector<FrameRow> SelectFrames(const std::vector<FrameRow>& frames,
                                   const FrameSelection& selection) {
  std::vector<FrameRow> kept;
  for (const FrameRow& f : frames) {
    if (f.frame_id >= selection.first && f.frame_id <= selection.last &&
        (f.frame_id - selection.first) % selection.step == 0) {
      kept.push_back(f);
    }
  }
  return kept;
}

// One image path a line: what the mapper and the feature extractor get.
std::string ImageList(const std::vector<FrameRow>& frames) {
  std::string list;
  for (const FrameRow& f : frames) list += f.image_path + "\n";
  return list;
}

// A reused step's folder must hold the image list of this selection.
void CheckReusedImageList(const std::string& list_path, const std::vector<FrameRow>& frames) {
  const std::string expected = ImageList(frames);
  const std::string found = IsRegularFile(list_path) ? ReadFileToString(list_path) : "";
  if (found != expected) {
    throw InputError(list_path + ": " + (found.empty() ? "missing" : "lists other frames") +
                     " (made for another --frames / --frame-step? drop --reuse or pass "
                     "--overwrite)");
  }
}

void ExportStep(const Database& db, const std::string& dir) {
  ColmapExportOptions options;
  options.scale_factor = RunConfigOf(db).features.scale_factor;
  if (!options.Check()) {
    throw InputError(db.path() + ": the run's features.scale_factor is below 1");
  }
  ScopedOutput out(dir, ScopedOutput::Kind::kDirectory, /*overwrite=*/false);
  ExportColmap(db, out.temp_path(), options);
  out.Commit();
}

// A reused export must be this run's.
void CheckReusedExport(const std::string& database, const std::vector<FrameRow>& frames,
                       const std::string& db_path) {
  std::set<std::string> theirs, ours;
  for (const ColmapImageRow& image :
       ColmapDatabase(database, ColmapDatabase::Mode::kReadOnly).ReadImages()) {
    theirs.insert(image.name);
  }
  for (const FrameRow& f : frames) ours.insert(f.image_path);
  if (theirs != ours) {
    throw InputError(database + ": its images are not the frames of " + db_path +
                     " (made from another run? drop --reuse or pass --overwrite)");
  }
}

// --mapper-option NAME=VALUE as COLMAP's "--NAME VALUE".
std::vector<std::string> MapperOptionFlags(const std::vector<std::string>& options) {
  std::vector<std::string> flags;
  for (const std::string& o : options) {
    const size_t eq = o.find('=');
    if (eq == 0 || eq == std::string::npos || eq + 1 == o.size() || StartsWith(o, "-")) {
      throw UsageError("--mapper-option needs NAME=VALUE (e.g. Mapper.init_max_forward_motion=1), "
                       "got '" + o + "'");
    }
    flags.push_back("--" + o.substr(0, eq));
    flags.push_back(o.substr(eq + 1));
  }
  return flags;
}

// `image_list`: the file naming the images to reconstruct (every image of
// the database when empty).
void MapperStep(const ColmapRunner& colmap, const std::string& database,
                const std::string& images, const std::vector<std::string>& extra_flags,
                const std::string& out_dir, const std::string& image_list = "") {
  std::vector<std::string> args = {"--database_path", database, "--image_path", images,
                                   "--output_path", out_dir};
  if (!image_list.empty()) {
    args.push_back("--image_list_path");
    args.push_back(image_list);
  }
  args.insert(args.end(), kFixedCameraFlags.begin(), kFixedCameraFlags.end());
  args.insert(args.end(), extra_flags.begin(), extra_flags.end());
  try {
    colmap.Run("mapper", args);
  } catch (const InputError&) {
    // COLMAP 3.8 ends with this line and exit code 1 when no initial pair
    // (or nothing at all) could be reconstructed.
    const std::string log = ReadFileToString(colmap.log_path());
    if (log.find("failed to create sparse model", log.size() > 4096 ? log.size() - 4096 : 0) ==
        std::string::npos) {
      throw;
    }
    throw InputError(database +
                     ": colmap mapper made no model (no good initial image pair; for forward "
                     "motion try --mapper-option Mapper.init_max_forward_motion=1); see " +
                     colmap.log_path());
  }
}

std::string JoinParams(const std::vector<double>& params) {
  std::string s;
  for (const double p : params) {
    char buf[40];
    std::snprintf(buf, sizeof(buf), "%.17g", p);
    s += (s.empty() ? "" : ",") + std::string(buf);
  }
  return s;
}

// COLMAP's own pipeline into `dir` (see the header).
void FullPipelineStep(const ColmapRunner& colmap, const Database& db,
                      const std::vector<FrameRow>& frames, const std::string& images,
                      const std::vector<std::string>& mapper_flags, const std::string& dir) {
  const std::vector<std::pair<camera_t, Camera>> cameras = db.ReadCameras();
  if (cameras.size() != 1) {
    throw InputError(db.path() + ": --full-pipeline needs a run with one camera (it has " +
                     std::to_string(cameras.size()) + ")");
  }
  const ColmapCamera camera =
      ToColmapCamera(cameras[0].second, 1, ColmapExportOptions::Coordinates::kDetected);
  const ColmapCameraModelInfo* model = FindColmapCameraModel(camera.model_id);
  THROW_CHECK(model != nullptr);

  ScopedOutput out(dir, ScopedOutput::Kind::kDirectory, /*overwrite=*/false);
  const std::string tmp = out.temp_path();
  WriteFileAtomically(tmp + "/image_list.txt", ImageList(frames));
  const std::string database = tmp + "/database.db";
  colmap.Run("feature_extractor",
             {"--database_path", database, "--image_path", images, "--image_list_path",
              tmp + "/image_list.txt", "--ImageReader.single_camera", "1",
              "--ImageReader.camera_model", model->name, "--ImageReader.camera_params",
              JoinParams(camera.params), "--SiftExtraction.use_gpu", "0"});
  colmap.Run("sequential_matcher",
             {"--database_path", database, "--SiftMatching.use_gpu", "0"});
  fs::create_directories(tmp + "/sparse");
  MapperStep(colmap, database, images, mapper_flags, tmp + "/sparse", tmp + "/image_list.txt");
  out.Commit();
}

// The models COLMAP wrote into `dir` (sub-folders 0, 1, ...), named
// "LABEL/N". No model is an InputError naming the log.
std::vector<NamedColmapModel> ReadModels(const std::string& dir, const std::string& label,
                                         const std::string& log_path) {
  std::vector<std::pair<long long, std::string>> numbered;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::optional<long long> n = ParseInt(e.path().filename().string());
    if (n && e.is_directory()) numbered.emplace_back(*n, e.path().filename().string());
  }
  std::sort(numbered.begin(), numbered.end());
  std::vector<NamedColmapModel> models;
  for (const auto& [n, name] : numbered) {
    models.push_back({label + "/" + name, ReadColmapModel(dir + "/" + name)});
  }
  if (models.empty()) {
    throw InputError(dir + ": colmap mapper made no model (see " + log_path + ")");
  }
  return models;
}

struct Reconstruction {
  std::string name;         // "slamdb_matches" or "colmap_full".
  std::string description;  // For the table.
  // Whose features and matches COLMAP reconstructed from, for the JSON
  // ("slamdb_orb" | "colmap_sift") and the table.
  std::string features;
  std::string features_text;
  std::string path;         // Where the models are.
  std::optional<double> colmap_s;
  std::vector<NamedColmapModel> models;
  ColmapCheckResult result;
};

// What both COLMAP steps need.
struct StepInputs {
  const ColmapRunner& colmap;
  const std::string& images;
  const std::vector<std::string>& mapper_flags;
  const std::vector<FrameRow>& frames;  // The selected frames.
  bool whole_run;                       // No frame left out by the selection.
  bool reuse;
};

// `colmap mapper` on the export's database (slamdb's matches) into `dir`,
// only the selected frames' images (listed in `dir`_image_list.txt beside
// it: `dir` holds only COLMAP's model folders).
Reconstruction SlamdbMatchesReconstruction(const StepInputs& in, const std::string& database,
                                           const std::string& dir) {
  Reconstruction rec;
  rec.name = "slamdb_matches";
  rec.description = "colmap mapper on slamdb's features and matches";
  rec.features = "slamdb_orb";
  rec.features_text =
      "slamdb's own ORB keypoints and matches, imported into COLMAP, which only triangulates "
      "and bundle-adjusts them: a drift they carry can show in COLMAP's model too";
  rec.path = dir;
  const std::string list = dir + "_image_list.txt";
  if (in.reuse && IsDirectory(dir)) {
    // A folder made before the image list existed holds the whole run.
    if (!(in.whole_run && !PathExists(list))) CheckReusedImageList(list, in.frames);
  } else {
    Progress("running colmap mapper on slamdb's matches (log: " + in.colmap.log_path() + ")");
    const Timer timer;
    ScopedOutput out(dir, ScopedOutput::Kind::kDirectory, /*overwrite=*/false);
    WriteFileAtomically(list, ImageList(in.frames));
    MapperStep(in.colmap, database, in.images, in.mapper_flags, out.temp_path(), list);
    out.Commit();
    rec.colmap_s = timer.ElapsedSeconds();
  }
  rec.models = ReadModels(dir, "mapped", in.colmap.log_path());
  return rec;
}

// COLMAP's own pipeline on the selected frames' images into `dir`.
Reconstruction FullPipelineReconstruction(const StepInputs& in, const Database& db,
                                          const std::string& dir) {
  Reconstruction rec;
  rec.name = "colmap_full";
  rec.description = "COLMAP's own pipeline: SIFT, sequential matching, mapper (calibrated camera)";
  rec.features = "colmap_sift";
  rec.features_text =
      "COLMAP's own SIFT features and sequential matches, independent of slamdb's";
  rec.path = dir + "/sparse";
  if (in.reuse && IsDirectory(dir)) {
    CheckReusedImageList(dir + "/image_list.txt", in.frames);
  } else {
    Progress("running COLMAP's own pipeline on " + in.images + " (log: " + in.colmap.log_path() +
             ")");
    const Timer timer;
    FullPipelineStep(in.colmap, db, in.frames, in.images, in.mapper_flags, dir);
    rec.colmap_s = timer.ElapsedSeconds();
  }
  rec.models = ReadModels(rec.path, "full/sparse", in.colmap.log_path());
  return rec;
}

template <typename F>
std::optional<double> Get(const std::optional<DisagreementStats>& s, F f) {
  if (!s) return std::nullopt;
  return f(*s);
}

std::vector<frame_t> FramesWhere(const ColmapCheckResult& r, bool posed, bool registered) {
  std::vector<frame_t> ids;
  for (const FrameComparison& c : r.frames) {
    if (c.posed_by_slamdb == posed && (c.model_index >= 0) == registered) ids.push_back(c.frame_id);
  }
  return ids;
}

void WriteStats(JsonWriter* w, const char* key, const std::optional<DisagreementStats>& s) {
  w->Key(key);
  if (!s) {
    w->Null();
    return;
  }
  w->BeginObject();
  w->Field("count", s->count);
  w->Field("median", s->median);
  w->Field("mean", s->mean);
  w->Field("max", s->max);
  w->EndObject();
}

// The reconstruction the check's verdict rests on: COLMAP's own pipeline when
// it ran (its features are independent of slamdb's), else the mapper on
// slamdb's matches.
const Reconstruction& DecidingReconstruction(const std::vector<Reconstruction>& reconstructions) {
  for (const Reconstruction& rec : reconstructions) {
    if (rec.features == "colmap_sift") return rec;
  }
  return reconstructions.front();
}

// "disagrees: 2 frames disagree, window scale max/min 3.1 > 1.5" and so on.
std::string VerdictText(const ColmapCheckResult& r, const ColmapCheckOptions& options) {
  std::string text = ToString(r.verdict);
  std::vector<std::string> why;
  if (r.disagree > 0) why.push_back(std::to_string(r.disagree) + " of " +
                                    std::to_string(r.agree + r.disagree) + " frames disagree");
  if (r.agree + r.disagree == 0) why.push_back("no frame posed by both in an aligned model");
  const std::string bound = FormatOptional("%g", options.max_scale_ratio);
  if (!r.scale_ratio) {
    why.push_back("window scale not measured: no model and map with 2 windows of " +
                  std::to_string(options.window_frames) + " common frames");
  } else {
    why.push_back("window scale max/min " + FormatOptional("%.3g", r.scale_ratio) +
                  (*r.scale_ratio > options.max_scale_ratio ? " > " : " <= ") + bound);
  }
  if (r.verdict == ColmapCheckVerdict::kAgrees) {
    why.insert(why.begin(), "every frame posed by both agrees");
  }
  std::string joined;
  for (const std::string& w : why) joined += (joined.empty() ? "" : ", ") + w;
  return text + " (" + joined + ")";
}

void WriteWindowScales(JsonWriter* w, const MapAlignment& a) {
  w->Key("windows").BeginArray();
  for (const ColmapWindowScale& window : a.windows) {
    w->BeginObject();
    w->Field("first_frame", window.first_frame);
    w->Field("last_frame", window.last_frame);
    w->Field("frames", window.frames);
    w->Field("scale", window.scale);
    w->Field("relative_scale", window.relative_scale);
    w->EndObject();
  }
  w->EndArray();
  w->Field("min_relative_scale", a.min_relative_scale);
  w->Field("max_relative_scale", a.max_relative_scale);
  w->Field("scale_ratio", a.scale_ratio);
}

// The selection, the window-scale bound and the verdict with what it rests on.
void WriteCheckFields(JsonWriter* w, const FrameSelection& selection,
                      const ColmapCheckOptions& options,
                      const std::vector<Reconstruction>& reconstructions) {
  w->Key("frame_range");
  if (selection.first == 0 && selection.last == std::numeric_limits<frame_t>::max()) {
    w->Null();
  } else {
    w->Value(std::to_string(selection.first) + ":" + std::to_string(selection.last));
  }
  w->Field("frame_step", selection.step);
  w->Field("window_frames", options.window_frames);
  w->Field("max_scale_ratio", options.max_scale_ratio);
  const Reconstruction& deciding = DecidingReconstruction(reconstructions);
  w->Field("check_verdict", ToString(deciding.result.verdict));
  w->Field("check_verdict_from", deciding.name);
  w->Field("check_verdict_features", deciding.features);
}

// One reconstruction's part of the JSON (see the header).
void WriteReconstruction(JsonWriter* w, const Reconstruction& rec) {
  const ColmapCheckResult& r = rec.result;
  w->BeginObject();
  w->Field("name", rec.name);
  w->Field("features", rec.features);
  w->Field("path", rec.path);
  w->Field("colmap_s", rec.colmap_s);
  w->Field("registered", r.colmap_registered);
  w->Field("unknown_images", r.unknown_images);
  w->Key("models").BeginArray();
  for (const ModelComparison& m : r.models) {
    w->BeginObject();
    w->Field("path", m.name);
    w->Field("images", m.images);
    w->Field("unknown_images", m.unknown_images);
    w->Field("slamdb_unposed", m.slamdb_unposed);
    w->Key("alignments").BeginArray();
    for (const MapAlignment& a : m.alignments) {
      w->BeginObject();
      w->Field("map_id", a.map_id);
      w->Field("common_frames", a.common_frames);
      w->Field("inliers", a.inliers);
      w->Field("trajectory_length", a.trajectory_length);
      w->Key("scale");
      if (a.slamdb_from_colmap) {
        w->Value(a.slamdb_from_colmap->scale);
      } else {
        w->Null();
      }
      w->Field("rotation_median_deg", Get(a.rotation_deg, [](auto& s) { return s.median; }));
      w->Field("rotation_max_deg", Get(a.rotation_deg, [](auto& s) { return s.max; }));
      w->Field("position_rel_median", Get(a.position_rel, [](auto& s) { return s.median; }));
      w->Field("position_rel_max", Get(a.position_rel, [](auto& s) { return s.max; }));
      WriteWindowScales(w, a);
      w->EndObject();
    }
    w->EndArray();
    w->EndObject();
  }
  w->EndArray();
  const auto posed_counts = [w](const char* key, const StatusCounts& c) {
    w->Key(key).BeginObject();
    w->Field("total", c.total());
    w->Field("tracked", c.tracked);
    w->Field("recovered", c.recovered);
    w->EndObject();
  };
  const auto unposed_counts = [w](const char* key, const StatusCounts& c) {
    w->Key(key).BeginObject();
    w->Field("total", c.total());
    w->Field("lost", c.lost);
    w->Field("unrecoverable", c.unrecoverable);
    w->EndObject();
  };
  posed_counts("both", r.both);
  posed_counts("only_slamdb", r.only_slamdb);
  unposed_counts("only_colmap", r.only_colmap);
  unposed_counts("neither", r.neither);
  w->Field("only_slamdb_frames", FormatIdRanges(FramesWhere(r, true, false)));
  w->Field("only_colmap_frames", FormatIdRanges(FramesWhere(r, false, true)));
  WriteStats(w, "rotation_deg", r.rotation_deg);
  WriteStats(w, "position", r.position);
  WriteStats(w, "position_rel", r.position_rel);
  w->Field("agree", r.agree);
  w->Field("disagree", r.disagree);
  w->Field("scale_ratio", r.scale_ratio);
  w->Field("check_verdict", ToString(r.verdict));
  w->Key("recovered").BeginObject();
  w->Field("total", r.slamdb.recovered);
  w->Field("agrees", r.recovered_agree);
  w->Field("disagrees", r.recovered_disagree);
  w->Field("not_registered", r.recovered_not_registered);
  w->Field("not_aligned", r.recovered_not_aligned);
  w->EndObject();
  w->Key("frames").BeginArray();
  for (const FrameComparison& c : r.frames) {
    w->BeginObject();
    w->Field("frame_id", c.frame_id);
    w->Field("image", c.image_path);
    w->Field("status", ToString(c.status));
    w->Key("map_id");
    if (c.map_id == kInvalidMapId) {
      w->Null();
    } else {
      w->Value(c.map_id);
    }
    w->Key("model");
    if (c.model_index < 0) {
      w->Null();
    } else {
      w->Value(r.models[c.model_index].name);
    }
    w->Field("rotation_deg", c.rotation_deg);
    w->Field("position", c.position);
    w->Field("position_rel", c.position_rel);
    w->Field("alignment_inlier", c.alignment_inlier);
    w->Field("verdict", ToString(c.verdict));
    w->EndObject();
  }
  w->EndArray();
  w->EndObject();
}

std::string JsonReport(const std::string& db_path, const std::string& images,
                       const std::string& work, const FrameSelection& selection,
                       const ColmapCheckOptions& options,
                       const std::vector<std::string>& mapper_options, int maps,
                       const std::vector<Reconstruction>& reconstructions) {
  JsonWriter w;
  w.BeginObject();
  w.Field("db", db_path);
  w.Field("images", images);
  w.Field("work", work);
  w.Field("max_rotation_deg", options.max_rotation_deg);
  w.Field("max_position_rel", options.max_position_rel);
  w.Field("min_common_frames", options.min_common_frames);
  WriteCheckFields(&w, selection, options, reconstructions);
  w.Key("mapper_options").BeginArray();
  for (const std::string& o : mapper_options) w.Value(o);
  w.EndArray();
  const StatusCounts& all = reconstructions.front().result.slamdb;
  w.Field("frames", all.total());
  w.Field("tracked", all.tracked);
  w.Field("recovered", all.recovered);
  w.Field("lost", all.lost);
  w.Field("unrecoverable", all.unrecoverable);
  w.Field("maps", maps);
  w.Key("reconstructions").BeginArray();
  for (const Reconstruction& rec : reconstructions) WriteReconstruction(&w, rec);
  w.EndArray();
  w.EndObject();
  return w.str() + "\n";
}

// A table row: the label in a column of its own, then the text.
void Row(std::ostringstream* s, const std::string& label, const std::string& text) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%-14s ", label.c_str());
  *s << buf << text << "\n";
}

// The models with their alignments, and the window scales of each aligned pair.
void ModelRows(std::ostringstream* s, const ColmapCheckResult& r) {
  for (const ModelComparison& m : r.models) {
    std::string text = std::to_string(m.images) + " images";
    if (m.unknown_images > 0) text += " (" + std::to_string(m.unknown_images) + " not slamdb's)";
    for (const MapAlignment& a : m.alignments) {
      text += "; map " + std::to_string(a.map_id) + ": " + std::to_string(a.common_frames) +
              " posed by both, ";
      if (a.slamdb_from_colmap) {
        text += "aligned on " + std::to_string(a.inliers) + ", scale " +
                FormatOptional("%.6g", a.slamdb_from_colmap->scale) + ", trajectory length " +
                FormatOptional("%.4g", a.trajectory_length);
      } else {
        text += "not aligned";
      }
    }
    Row(s, "  " + m.name, text);
    for (const MapAlignment& a : m.alignments) {
      if (a.windows.empty()) continue;
      std::string w;
      for (const ColmapWindowScale& window : a.windows) {
        w += (w.empty() ? "" : ", ") + std::to_string(window.first_frame) + "-" +
             std::to_string(window.last_frame) + " " +
             FormatOptional("%.3f", window.relative_scale);
      }
      Row(s, "  window scale", "map " + std::to_string(a.map_id) + " (slamdb onto COLMAP, " +
                                   "relative to the global scale): " + w + "; max/min " +
                                   FormatOptional("%.3f", a.scale_ratio));
    }
  }
}

// Every recovered frame, and every other frame that disagrees.
void FrameRows(std::ostringstream* s, const ColmapCheckResult& r) {
  char buf[512];
  bool header = false;
  for (const FrameComparison& c : r.frames) {
    if (c.status != FrameStatus::kRecovered && c.verdict != ColmapVerdict::kDisagrees) continue;
    if (!header) {
      std::snprintf(buf, sizeof(buf), "  %7s  %-10s %4s  %-12s %9s %11s %8s  %s\n", "frame",
                    "status", "map", "model", "rot_deg", "position", "pos_%", "verdict");
      *s << "\n" << buf;
      header = true;
    }
    const std::string model = c.model_index < 0 ? "-" : r.models[c.model_index].name;
    const std::string map = c.map_id == kInvalidMapId ? "-" : std::to_string(c.map_id);
    const std::optional<double> percent =
        c.position_rel ? std::optional<double>(100 * *c.position_rel) : std::nullopt;
    std::snprintf(buf, sizeof(buf), "  %7lld  %-10s %4s  %-12s %9s %11s %8s  %s\n",
                  static_cast<long long>(c.frame_id), ToString(c.status), map.c_str(),
                  model.c_str(), FormatOptional("%.3f", c.rotation_deg).c_str(),
                  FormatOptional("%.4g", c.position).c_str(),
                  FormatOptional("%.3f", percent).c_str(), ToString(c.verdict));
    *s << buf;
  }
}

// One reconstruction's part of the table.
void ReconstructionRows(std::ostringstream* s, const Reconstruction& rec,
                        const ColmapCheckOptions& options) {
  const ColmapCheckResult& r = rec.result;
  *s << "\n" << rec.description << " (" << rec.path;
  if (rec.colmap_s) {
    *s << ", COLMAP " << FormatOptional("%.1f", rec.colmap_s) << " s";
  } else {
    *s << ", reused";
  }
  *s << ")\n";
  Row(s, "  features", rec.features_text);
  ModelRows(s, r);
  Row(s, "  registered",
      "both " + std::to_string(r.both.total()) + " (tracked " + std::to_string(r.both.tracked) +
          ", recovered " + std::to_string(r.both.recovered) + "), only slamdb " +
          std::to_string(r.only_slamdb.total()) + " (tracked " +
          std::to_string(r.only_slamdb.tracked) + ", recovered " +
          std::to_string(r.only_slamdb.recovered) + "), only COLMAP " +
          std::to_string(r.only_colmap.total()) + " (lost " + std::to_string(r.only_colmap.lost) +
          ", unrecoverable " + std::to_string(r.only_colmap.unrecoverable) + "), neither " +
          std::to_string(r.neither.total()));
  const std::vector<frame_t> only_slamdb = FramesWhere(r, true, false);
  const std::vector<frame_t> only_colmap = FramesWhere(r, false, true);
  if (!only_slamdb.empty()) Row(s, "  only slamdb", "frames " + FormatIdRanges(only_slamdb));
  if (!only_colmap.empty()) Row(s, "  only COLMAP", "frames " + FormatIdRanges(only_colmap));
  if (r.rotation_deg) {
    Row(s, "  rotation", "median " + FormatOptional("%.3f", r.rotation_deg->median) +
                             " deg, max " + FormatOptional("%.3f", r.rotation_deg->max) +
                             " deg (" + std::to_string(r.rotation_deg->count) + " frames)");
    Row(s, "  position", "median " + FormatOptional("%.4g", r.position->median) + ", max " +
                             FormatOptional("%.4g", r.position->max) + " (slamdb units); median " +
                             FormatOptional("%.3f", 100 * r.position_rel->median) + " %, max " +
                             FormatOptional("%.3f", 100 * r.position_rel->max) +
                             " % of the trajectory length");
  } else {
    Row(s, "  disagreement", "n/a (no frame posed by both in an aligned model)");
  }
  Row(s, "  verdicts", std::to_string(r.agree) + " agree, " + std::to_string(r.disagree) +
                           " disagree; recovered " + std::to_string(r.slamdb.recovered) + ": " +
                           std::to_string(r.recovered_agree) + " agree, " +
                           std::to_string(r.recovered_disagree) + " disagree, " +
                           std::to_string(r.recovered_not_registered) +
                           " not registered by COLMAP, " +
                           std::to_string(r.recovered_not_aligned) + " not aligned");
  Row(s, "  verdict", VerdictText(r, options));
  FrameRows(s, r);
}

std::string TableReport(const std::string& db_path, const std::string& images,
                        const std::string& work, const ColmapCheckOptions& options, int maps,
                        int run_frames, const std::vector<Reconstruction>& reconstructions) {
  std::ostringstream s;
  const StatusCounts& all = reconstructions.front().result.slamdb;
  const std::string compared =
      all.total() == run_frames
          ? std::to_string(all.total()) + " frames"
          : std::to_string(all.total()) + " of its " + std::to_string(run_frames) +
                " frames (--frames / --frame-step)";
  Row(&s, "database", db_path + ": " + compared + " (tracked " + std::to_string(all.tracked) +
                          ", recovered " + std::to_string(all.recovered) + ", lost " +
                          std::to_string(all.lost) + ", unrecoverable " +
                          std::to_string(all.unrecoverable) + "), " + std::to_string(maps) +
                          (maps == 1 ? " map" : " maps"));
  Row(&s, "images", images);
  Row(&s, "work", work + " (COLMAP's output in " + work + "/colmap.log, this report as JSON in " +
                      work + "/check.json)");
  Row(&s, "alignment", "Sim(3) from COLMAP to slamdb per COLMAP model and slamdb map: rotation "
                       "from the orientations, scale and offset from the camera centres, "
                       "refitted on the frames that agree");
  Row(&s, "disagrees", "rotation > " + FormatOptional("%g", options.max_rotation_deg) +
                           " deg or position > " +
                           FormatOptional("%g", 100 * options.max_position_rel) +
                           " % of the slamdb map's trajectory length");
  Row(&s, "window scale", "the same fit per window of " + std::to_string(options.window_frames) +
                              " frames posed by both; the check agrees when every frame agrees "
                              "and max/min <= " +
                              FormatOptional("%g", options.max_scale_ratio));
  for (const Reconstruction& rec : reconstructions) ReconstructionRows(&s, rec, options);
  const Reconstruction& deciding = DecidingReconstruction(reconstructions);
  s << "\n";
  Row(&s, "verdict", VerdictText(deciding.result, options));
  Row(&s, "rests on", deciding.name + ": " + deciding.features_text);
  return s.str();
}

// The tool's options (see the header).
void AddOptions(ArgParser* args) {
  args->AddOption("db", "database of a slamdb run (not changed)");
  args->AddOption("work",
                  "folder for COLMAP's files: export/, mapped/N, mapped_image_list.txt, full/, "
                  "colmap.log, check.json "
                  "(made when missing)");
  args->AddOption("images", "the run's dataset folder, where the frames' image paths lead "
                            "(default: the folder the run recorded)");
  args->AddFlag("full-pipeline",
                "also run COLMAP's own SIFT extraction, sequential matching and mapper on the "
                "images (into WORK/full)");
  args->AddFlag("json", "print the JSON report (also in WORK/check.json) instead of the table");
  args->AddOption("colmap", "COLMAP 3.8 executable (default: colmap in PATH)");
  args->AddOption("max-rotation-deg",
                  "a frame disagrees when its rotation differs by more than this, degrees (3)");
  args->AddOption("max-position-rel",
                  "a frame disagrees when its position differs by more than this fraction of "
                  "the trajectory length of its slamdb map (0.02)");
  args->AddOption("min-common-frames",
                  "frames posed by both that aligning a COLMAP model to a slamdb map needs (5)");
  args->AddOption("frames",
                  "only frames FIRST:LAST of the run go to COLMAP and into the comparison "
                  "(default: every frame)");
  args->AddOption("frame-step", "only every K-th frame from FIRST (1)");
  args->AddOption("window-frames",
                  "frames posed by both per window of the window-scale comparison (50)");
  args->AddOption("max-scale-ratio",
                  "the check agrees only when the largest window scale (slamdb's trajectory "
                  "onto COLMAP's, relative to the global scale) over the smallest is at most "
                  "this (1.5)");
  args->AddOption("mapper-option",
                  "NAME=VALUE passed to every colmap mapper as --NAME VALUE, repeatable (e.g. "
                  "Mapper.init_max_forward_motion=1 for a car driving forward)");
  args->AddFlag("reuse",
                "keep the COLMAP results already in WORK and run only the missing steps");
  args->AddFlag("overwrite", "replace the tool's earlier results in WORK");
  args->Required("db");
  args->Required("work");
  args->Excludes("reuse", "overwrite");
}

}  // namespace

int RunSlamdbColmapCheck(int argc, char** argv) {
  return RunTool(kProgram, [&]() {
    ArgParser args(kProgram,
                   "Cross-checks a run with COLMAP (the colmap binary, run as a subprocess): "
                   "exports the run into WORK/export, runs colmap mapper on slamdb's own "
                   "features and matches and, with --full-pipeline, COLMAP's own SIFT pipeline; "
                   "aligns each COLMAP model to each slamdb map by Sim(3) and reports the frames "
                   "registered by each, a verdict per recovered frame, the scale of slamdb's "
                   "trajectory onto COLMAP's per window of frames, and a verdict of the whole "
                   "check with whose features it rests on (COLMAP's own SIFT with "
                   "--full-pipeline, else slamdb's matches). COLMAP's output goes to "
                   "WORK/colmap.log.");
    AddOptions(&args);
    if (!args.ParseOrPrintHelp(argc, argv)) return 0;
    const std::vector<std::string> mapper_flags = MapperOptionFlags(args.GetAll("mapper-option"));
    ColmapCheckOptions options;
    options.max_rotation_deg = args.GetDouble("max-rotation-deg", options.max_rotation_deg);
    options.max_position_rel = args.GetDouble("max-position-rel", options.max_position_rel);
    options.min_common_frames = args.GetInt("min-common-frames", options.min_common_frames);
    options.window_frames = args.GetInt("window-frames", options.window_frames);
    options.max_scale_ratio = args.GetDouble("max-scale-ratio", options.max_scale_ratio);
    if (!options.Check()) {
      throw UsageError(
          "--max-rotation-deg and --max-position-rel must be > 0, --min-common-frames >= 3, "
          "--window-frames >= 3, --max-scale-ratio >= 1");
    }
    const FrameSelection selection =
        ParseFrameSelection(args.GetOptional("frames"), args.GetInt("frame-step", 1));

    // Every input is checked before anything is written.
    const Database db(args.Get("db"), Database::Mode::kReadOnly);
    const std::vector<FrameRow> frames = db.ReadFrames();
    if (frames.empty()) throw InputError(db.path() + ": the run has no frames");
    if (db.run_id() != 1) {
      throw InputError(db.path() + ": holds " + std::to_string(db.run_id()) +
                       " runs (made by slamdb_run --map); the check takes a "
                       "database of one run");
    }
    const std::vector<FrameRow> selected = SelectFrames(frames, selection);
    if (selected.empty()) {
      throw InputError(db.path() + ": no frame of the run in --frames " + args.Get("frames"));
    }
    std::string images;
    if (const std::optional<std::string> given = args.GetOptional("images")) {
      images = WithoutTrailingSlashes(*given);
    } else {
      const std::optional<RunInfo> run = db.ReadRun();
      if (!run || run->dataset_path.empty()) {
        throw UsageError(db.path() + " records no dataset folder; --images is required");
      }
      images = run->dataset_path;
    }
    // A video's frames go to WORK/images as image files once WORK is made.
    const std::string video = HasVideoExtension(images) ? images : "";
    if (!video.empty() && !IsRegularFile(video)) throw InputError(video + ": no such file");
    if (video.empty()) {
      if (!IsDirectory(images)) throw InputError(images + ": no such folder");
      for (const FrameRow& f : selected) {
        if (!IsRegularFile(JoinPath(images, f.image_path))) {
          throw InputError(images + ": no image " + f.image_path + " (frame " +
                           std::to_string(f.frame_id) + "); --images must be the run's dataset");
        }
      }
    }
    const std::string colmap = FindExecutable(args.GetOptional("colmap").value_or("colmap"));
    const std::string work = WithoutTrailingSlashes(args.Get("work"));
    const bool reuse = args.Has("reuse");
    PrepareWork(work, reuse, args.Has("overwrite"));
    if (!video.empty()) {
      images = work + "/images";
      if (!(reuse && IsDirectory(images))) {
        Progress("writing the video's frames to " + images);
        ScopedOutput out(images, ScopedOutput::Kind::kDirectory, /*overwrite=*/true);
        std::vector<std::string> names;
        for (const FrameRow& f : frames) names.push_back(f.image_path);
        WriteVideoFramesAsImages(video, names, out.temp_path());
        out.Commit();
      }
    }
    const ColmapRunner runner(colmap, work + "/colmap.log");
    const int maps = static_cast<int>(db.ReadMaps().size());

    std::vector<Reconstruction> reconstructions;
    const std::string export_dir = work + "/export";
    if (reuse && IsDirectory(export_dir)) {
      CheckReusedExport(export_dir + "/database.db", frames, db.path());
    } else {
      Progress("exporting the run to " + export_dir);
      ExportStep(db, export_dir);
    }
    const StepInputs inputs{runner, images, mapper_flags, selected,
                            selected.size() == frames.size(), reuse};
    reconstructions.push_back(SlamdbMatchesReconstruction(inputs, export_dir + "/database.db",
                                                          work + "/mapped"));
    if (args.Has("full-pipeline")) {
      reconstructions.push_back(FullPipelineReconstruction(inputs, db, work + "/full"));
    }
    for (Reconstruction& rec : reconstructions) {
      rec.result = CompareWithColmap(selected, rec.models, options);
    }

    const std::string json =
        JsonReport(db.path(), images, work, selection, options, args.GetAll("mapper-option"), maps,
                   reconstructions);
    WriteFileAtomically(work + "/check.json", json);
    std::cout << (args.Has("json")
                      ? json
                      : TableReport(db.path(), images, work, options, maps,
                                    static_cast<int>(frames.size()), reconstructions));
    return 0;
  });
}

}  // namespace slamdb
