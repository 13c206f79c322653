#include "app/export_tool.h"

#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "app/cli.h"
#include "app/config.h"
#include "db/database.h"
#include "export/colmap_export.h"
#include "io/video.h"
#include "util/check.h"
#include "util/output_path.h"
#include "util/timer.h"

namespace slamdb {
namespace {

constexpr char kProgram[] = "slamdb_export_colmap";

// "out/" names the same folder as "out"; the temporary must be its sibling.
std::string WithoutTrailingSlashes(std::string path) {
  while (path.size() > 1 && path.back() == '/') path.pop_back();
  return path;
}

// Whether an existing --out may be replaced: an empty folder (what COLMAP
// users make before running a tool) always, anything else with --overwrite.
bool MayReplace(const std::string& out, bool overwrite) {
  if (!PathExists(out)) return false;
  std::error_code ec;
  if (IsDirectory(out) && std::filesystem::is_empty(out, ec) && !ec) return true;
  if (overwrite) return true;
  throw InputError(out + ": exists and is not empty (refusing to overwrite; pass --overwrite)");
}

// `images`: the folder COLMAP's --image_path should name (the dataset's, or
// OUT/images holding `frames_written` video frames).
void PrintSummary(const ColmapExportSummary& s, const std::string& out,
                  const std::string& images, size_t frames_written, double wall_s) {
  std::printf(
      "database.db    %d images, %d camera%s, %lld keypoints; %d image pairs (%d with "
      "both frames posed in one map), %lld matches",
      s.images, s.cameras, s.cameras == 1 ? "" : "s", static_cast<long long>(s.keypoints),
      s.image_pairs, s.calibrated_pairs, static_cast<long long>(s.matches));
  if (s.conflicting_matches > 0) {
    std::printf(" (%lld conflicting ones left out)", static_cast<long long>(s.conflicting_matches));
  }
  std::printf("\n");
  for (const ColmapModelSummary& m : s.models) {
    std::printf(
        "%-14s map %lld: %d images, %d points, %lld observations, mean reprojection "
        "error %.3f px",
        m.dir.c_str(), static_cast<long long>(m.map_id), m.images, m.points,
        static_cast<long long>(m.observations), m.mean_error_px);
    if (m.short_tracks > 0)
      std::printf("; %d points with < 2 observations left out", m.short_tracks);
    std::printf("\n");
  }
  for (map_t id : s.empty_maps) {
    std::printf("map %lld        no posed frame, no model\n", static_cast<long long>(id));
  }
  std::printf("wall time      %.2f s\n", wall_s);
  if (frames_written > 0) {
    std::printf("images         %zu video frames written to %s\n", frames_written, images.c_str());
  }
  // The camera is calibrated: COLMAP should keep it fixed.
  std::printf(
      "reconstruct    mkdir %s/mapped && colmap mapper --database_path %s/database.db "
      "--image_path %s --output_path %s/mapped --Mapper.ba_refine_focal_length 0 "
      "--Mapper.ba_refine_principal_point 0 --Mapper.ba_refine_extra_params 0\n",
      out.c_str(), out.c_str(), images.c_str(), out.c_str());
}

}  // namespace

int RunSlamdbExportColmap(int argc, char** argv) {
  return RunTool(kProgram, [&]() {
    ArgParser args(kProgram,
                   "Writes a run in COLMAP 3.8's formats: OUT/database.db with every frame's ORB "
                   "keypoints, descriptors and slamdb's matches as verified two-view geometries, "
                   "and OUT/sparse/N/{cameras,images,points3D}.{txt,bin}, one model per map. "
                   "COLMAP ids are slamdb's + 1; keypoints are shifted by +0.5 to COLMAP's pixel "
                   "convention. Prints the colmap mapper command that reconstructs from slamdb's "
                   "own matches.");
    args.AddOption("db", "database of a slamdb run (not changed)");
    args.AddOption("out", "output folder: database.db and sparse/N (must not exist or be empty)");
    args.AddOption("map", "export only map N, into sparse/0");
    args.AddFlag("all-maps", "export every map, sparse/0, 1, ... in map id order (default)");
    args.AddFlag("undistorted",
                 "PINHOLE camera with the undistorted keypoints (default: the run's camera "
                 "model with the keypoints as detected in the images)");
    args.AddFlag("overwrite", "replace a non-empty output folder");
    args.Required("db");
    args.Required("out");
    args.Excludes("map", "all-maps");
    if (!args.ParseOrPrintHelp(argc, argv)) return 0;
    const Timer wall;

    // Check every input before creating any output.
    const Database db(args.Get("db"), Database::Mode::kReadOnly);
    ColmapExportOptions options;
    if (args.Has("map")) options.map_id = args.GetInt("map", 0);
    if (args.Has("undistorted")) {
      options.coordinates = ColmapExportOptions::Coordinates::kUndistorted;
    }
    options.scale_factor = RunConfigOf(db).features.scale_factor;
    if (!options.Check()) {
      throw InputError(db.path() + ": the run's features.scale_factor is below 1");
    }
    const std::string out = WithoutTrailingSlashes(args.Get("out"));
    ScopedOutput output(out, ScopedOutput::Kind::kDirectory,
                        MayReplace(out, args.Has("overwrite")));

    const ColmapExportSummary summary = ExportColmap(db, output.temp_path(), options);
    // A video's frames are no files COLMAP can read: they go out as images.
    const std::optional<RunInfo> run = db.ReadRun();
    std::string images = run && !run->dataset_path.empty() ? run->dataset_path : "DATASET";
    size_t frames_written = 0;
    if (run && HasVideoExtension(run->dataset_path)) {
      const std::string dir = output.temp_path() + "/images";
      std::filesystem::create_directories(dir);
      std::vector<std::string> names;
      for (const FrameRow& f : db.ReadFrames()) names.push_back(f.image_path);
      frames_written = WriteVideoFramesAsImages(run->dataset_path, names, dir);
      images = out + "/images";
    }
    output.Commit();
    PrintSummary(summary, out, images, frames_written, wall.ElapsedSeconds());
    return 0;
  });
}

}  // namespace slamdb
