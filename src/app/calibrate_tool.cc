#include "app/calibrate_tool.h"

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "app/cli.h"
#include "app/self_calibration.h"
#include "db/database.h"
#include "io/camera_file.h"
#include "util/check.h"
#include "util/json.h"
#include "util/output_path.h"
#include "util/timer.h"

namespace slamdb {
namespace {

constexpr char kProgram[] = "slamdb_calibrate";

// Frames per second of the run: (frames - 1) / time span, when positive.
std::optional<double> FrameRateOf(const std::vector<FrameRow>& frames) {
  if (frames.size() < 2) return std::nullopt;
  const double span = frames.back().timestamp - frames.front().timestamp;
  if (!(span > 0)) return std::nullopt;
  return static_cast<double>(frames.size() - 1) / span;
}

double Percent(double from, double to) { return 100.0 * (to - from) / from; }

}  // namespace

int RunSlamdbCalibrate(int argc, char** argv) {
  return RunTool(kProgram, [&]() {
    ArgParser args(kProgram,
                   "Refines the run camera's intrinsics from the run's map (self-calibration, "
                   "images only, no ground truth): one global bundle adjustment of the keyframe "
                   "poses, points and fx, cx, cy, k1, k2. Prints the given and refined values with their "
                   "standard deviation, the reprojection error before and after and the next "
                   "slamdb_run --camera command; writes the camera in the slamdb camera.yaml "
                   "format.");
    args.AddOption("db", "database of a finished slamdb run (not changed)");
    args.AddOption("out", "camera file to write (slamdb camera.yaml format)");
    args.AddOption("map", "the map to calibrate from (default: the one with most keyframes)");
    args.AddFlag("refine-aspect-ratio",
                 "refine fy apart from fx (default: keep the given fy / fx; a camera moving in "
                 "a plane and turning about its normal, as a car, does not determine it)");
    args.AddFlag("fixed-principal-point", "keep the given cx, cy");
    args.AddFlag("fixed-distortion", "keep the given radial distortion k1, k2 (default: refine them)");
    args.AddFlag("json", "print one JSON object instead of a table");
    args.AddFlag("overwrite", "replace an existing --out");
    args.Required("db");
    args.Required("out");
    if (!args.ParseOrPrintHelp(argc, argv)) return 0;
    const Timer wall;

    // Check every input before creating any output.
    const Database db(args.Get("db"), Database::Mode::kReadOnly);
    std::optional<map_t> map_id;
    if (args.Has("map")) map_id = args.GetInt("map", 0);
    ScopedOutput out(args.Get("out"), ScopedOutput::Kind::kFile, args.Has("overwrite"));

    IntrinsicsRefinementOptions options;
    options.refine_aspect_ratio = args.Has("refine-aspect-ratio");
    options.refine_principal_point = !args.Has("fixed-principal-point");
    options.refine_radial_distortion = !args.Has("fixed-distortion");
    const RunCalibration c = CalibrateFromRun(db, map_id, options);
    const IntrinsicsRefinementResult& r = c.result;
    const Camera& given = c.given;
    if (!r.success) {
      throw InputError(db.path() + ": map " + std::to_string(c.map_id) + " (" +
                       std::to_string(c.num_keyframes) +
                       (c.num_keyframes == 1 ? " keyframe, " : " keyframes, ") +
                       std::to_string(r.num_observations) + " observations): " + r.failure);
    }
    char comment[512];
    std::snprintf(comment, sizeof(comment),
                  "Refined by slamdb_calibrate from %s, map %lld (%zu keyframes, %d "
                  "observations): fx %.3f fy %.3f cx %.3f cy %.3f k1 %.6f k2 %.6f were given.",
                  db.path().c_str(), static_cast<long long>(c.map_id),
                  c.num_keyframes, r.num_observations, given.fx, given.fy,
                  given.cx, given.cy, given.k1, given.k2);
    WriteCameraYaml(out.temp_path(), r.camera, FrameRateOf(db.ReadFrames()), comment);
    out.Commit();

    if (args.Has("json")) {
      JsonWriter w;
      w.BeginObject();
      w.Field("map_id", static_cast<long long>(c.map_id));
      w.Field("keyframes", c.num_keyframes);
      w.Field("points", c.num_points);
      w.Field("observations", r.num_observations);
      w.Field("inliers", r.num_inliers);
      for (const char* which : {"given", "refined"}) {
        const Camera& c = std::string(which) == "given" ? given : r.camera;
        w.Key(which).BeginObject();
        w.Field("fx", c.fx).Field("fy", c.fy).Field("cx", c.cx).Field("cy", c.cy);
        w.Field("k1", c.k1).Field("k2", c.k2);
        w.EndObject();
      }
      if (r.has_sigmas) {
        w.Key("sigma").BeginObject();
        w.Field("fx", r.fx_sigma).Field("fy", r.fy_sigma).Field("cx", r.cx_sigma).Field("cy", r.cy_sigma);
        w.Field("k1", r.k1_sigma).Field("k2", r.k2_sigma);
        w.EndObject();
      } else {
        w.Key("sigma").Null();
      }
      w.Field("initial_rms_px", r.initial_rms_px);
      w.Field("final_rms_px", r.final_rms_px);
      w.Field("iterations", r.num_iterations);
      w.Field("converged", r.converged);
      w.Field("out", out.final_path());
      w.EndObject();
      std::cout << w.str() << "\n";
      return 0;
    }
    std::printf("map            %lld: %zu keyframes, %zu points, %d observations (%d inliers)\n",
                static_cast<long long>(c.map_id), c.num_keyframes, c.num_points,
                r.num_observations, r.num_inliers);
    std::printf("               %12s %12s %9s%s\n", "given", "refined", "change",
                r.has_sigmas ? "     sigma" : "");
    const double g[6] = {given.fx, given.fy, given.cx, given.cy, given.k1, given.k2};
    const double f[6] = {r.camera.fx, r.camera.fy, r.camera.cx, r.camera.cy, r.camera.k1,
                         r.camera.k2};
    const char* names[6] = {"fx", "fy", "cx", "cy", "k1", "k2"};
    const double sigma[6] = {r.fx_sigma, r.fy_sigma, r.cx_sigma, r.cy_sigma, r.k1_sigma,
                             r.k2_sigma};
    for (int i = 0; i < 6; ++i) {
      if (i < 4) {
        std::printf("%-14s %12.3f %12.3f %+8.2f%%", names[i], g[i], f[i], Percent(g[i], f[i]));
        if (r.has_sigmas) std::printf(" %9.3f", sigma[i]);
      } else {  // Distortion: the change is absolute (the given one may be 0).
        std::printf("%-14s %12.6f %12.6f %+9.6f", names[i], g[i], f[i], f[i] - g[i]);
        if (r.has_sigmas) std::printf(" %9.6f", sigma[i]);
      }
      std::printf("\n");
    }
    if (!r.has_sigmas) {
      std::printf("sigma          not available: the covariance at the solution is rank deficient "
                  "(some of the map is not determined); treat the result with care\n");
    }
    std::printf("reprojection   rms %.3f px with the given camera, %.3f px refined (inliers)\n",
                r.initial_rms_px, r.final_rms_px);
    std::printf("solver         %d iterations%s; wall time %.1f s\n", r.num_iterations,
                r.converged ? ", converged" : ", iteration limit reached", wall.ElapsedSeconds());
    std::printf("wrote          %s\n", out.final_path().c_str());
    const std::optional<RunInfo> run = db.ReadRun();
    const std::string dataset = run && !run->dataset_path.empty() ? run->dataset_path : "DIR";
    std::printf("next           slamdb_run --dataset %s --camera %s --db NEW.db\n",
                dataset.c_str(), out.final_path().c_str());
    return 0;
  });
}

}  // namespace slamdb
