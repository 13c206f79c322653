#include "app/run_sequence.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <unistd.h>
#include <optional>
#include <thread>
#include <vector>

#include "app/map_loader.h"
#include "features/orb_extractor.h"
#include "io/image_prefetch.h"
#include "io/video.h"
#include "util/output_path.h"
#include "util/check.h"
#include "util/timer.h"

namespace slamdb {
namespace {

// Frames decoded ahead of the tracker in threaded mode: enough to hide a slow
// decode (a JPEG takes 2-10 ms here), few enough to cost little memory (a
// KITTI frame is 0.47 MB grey).
constexpr size_t kPrefetchFrames = 4;

}  // namespace

double DatasetFrameRate(const Dataset& dataset) {
  std::vector<double> steps;
  for (size_t i = 1; i < dataset.frames.size(); ++i) {
    steps.push_back(dataset.frames[i].timestamp - dataset.frames[i - 1].timestamp);
  }
  if (steps.empty()) return 30;
  std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
  const double step = steps[steps.size() / 2];
  return step > 0 ? 1.0 / step : 30;
}

Camera GuessCameraFromFirstFrame(const Dataset& dataset) {
  THROW_CHECK(!dataset.frames.empty());
  cv::Mat first;
  std::string error;
  FrameReader reader;
  if (!reader.Read(dataset.ImagePath(0), &first, &error)) {
    throw InputError(dataset.ImagePath(0) + ": " + error +
                     " (the first frame gives the image size of the guessed camera)");
  }
  return GuessedCamera(first.cols, first.rows);
}

void PrepareRun(const Dataset& dataset, const Camera& camera,
                const std::string& camera_source, SlamdbConfig* config) {
  if (!dataset.frames.empty()) {
    cv::Mat first;
    std::string error;
    FrameReader reader;
    if (reader.Read(dataset.ImagePath(0), &first, &error) &&
        (first.cols != camera.width || first.rows != camera.height)) {
      throw InputError(dataset.ImagePath(0) + ": image is " +
                       std::to_string(first.cols) + "x" + std::to_string(first.rows) +
                       " but camera " + camera_source + " is " +
                       std::to_string(camera.width) + "x" + std::to_string(camera.height));
    }
  }
  if (config->tracking.keyframes.max_frames == 0) {
    config->tracking.keyframes.max_frames =
        static_cast<int>(std::lround(DatasetFrameRate(dataset)));
  }
}

namespace {

struct ResumePoint {
  size_t next_frame = 0;  // Dataset index.
  std::optional<Map> map;  // To relocalize in; none before a map.
  // --resume: the run's other maps still in the atlas at the kill (not
  // merged away, with keyframes), to relocalize and merge in too.
  std::vector<Map> other_maps;
  point3d_t next_point_id = 0;
  map_t next_map_id = 0;
};

// The ids after every map and point in `db`, and map `map_id` rebuilt from
// its rows (none for kInvalidMapId or a map without keyframes).
ResumePoint StartInMap(const Database& db, map_t map_id, const SlamdbConfig& config) {
  ResumePoint r;
  for (const MapRecord& m : db.ReadMaps()) {
    r.next_map_id = std::max<map_t>(r.next_map_id, m.map_id + 1);
  }
  for (const MapPointRecord& p : db.ReadMapPoints()) {
    r.next_point_id = std::max<point3d_t>(r.next_point_id, p.point_id + 1);
  }
  if (map_id != kInvalidMapId) {
    Map map = LoadMap(db, map_id,
                      PyramidScaleFactors(config.features.num_levels,
                                          config.features.scale_factor));
    if (map.NumKeyframes() > 0) r.map = std::move(map);
  }
  return r;
}

// The maps of the run in `db` left at its end (maps_at_end: not merged
// away) that have keyframes, but `active_map_id`, by id.
std::vector<Map> LoadOtherMaps(const Database& db, map_t active_map_id,
                               const SlamdbConfig& config) {
  const std::vector<double> scale_factors =
      PyramidScaleFactors(config.features.num_levels, config.features.scale_factor);
  std::vector<Map> maps;
  for (const MapAtEnd& m : db.ReadMapsAtEnd()) {
    if (m.map_id == active_map_id || m.keyframes == 0) continue;
    Map map = LoadMap(db, m.map_id, scale_factors);
    if (map.NumKeyframes() > 0) maps.push_back(std::move(map));
  }
  return maps;
}

// Where an unfinished run in `db` goes on: in the map of its last tracked
// frame, or (a --map run that never tracked) in the map it loaded. Throws
// InputError for a finished run.
ResumePoint FindResumePoint(Database& db, const SlamdbConfig& config) {
  const std::optional<RunInfo> run = db.ReadRun();
  if (!run) throw InputError(db.path() + ": holds no run");
  if (!run->finished_at.empty()) {
    throw InputError(db.path() + ": the run finished at " + run->finished_at +
                     "; nothing to resume");
  }
  const std::vector<FrameRow> rows = db.ReadFrames();
  map_t map_id = kInvalidMapId;
  for (auto it = rows.rbegin(); it != rows.rend(); ++it) {
    if (it->status == FrameStatus::kTracked && it->map_id != kInvalidMapId) {
      map_id = it->map_id;
      break;
    }
  }
  if (map_id == kInvalidMapId) {
    for (const EventRecord& e : db.ReadEvents()) {
      if (e.type == EventType::kMapLoaded) map_id = e.map_id;
    }
  }
  ResumePoint r = StartInMap(db, map_id, config);
  if (r.map) r.other_maps = LoadOtherMaps(db, map_id, config);
  r.next_frame = rows.size();
  EventRecord e;
  e.type = EventType::kResume;
  e.frame_id = rows.empty() ? kInvalidFrameId : rows.back().frame_id;
  e.map_id = r.map ? map_id : kInvalidMapId;
  e.detail = "resumed after " + std::to_string(rows.size()) + " committed frames" +
             (r.map ? ", relocalizing in map " + std::to_string(map_id) : "");
  if (!r.other_maps.empty()) {
    e.detail += " (and in map";
    for (const Map& m : r.other_maps) e.detail += " " + std::to_string(m.id());
    e.detail += ")";
  }
  db.WriteEvent(e);
  return r;
}

// Copies the database at `from` to `to` under a temporary name renamed into
// place, so `to` never holds half a copy.
void CopyDatabase(const std::string& from, const std::string& to) {
  MakeDatabaseFileAtomically(to, "copying", [&](const std::string& temp) {
    const Database source(from, Database::Mode::kReadOnly);
    source.CopyTo(temp);
  });
}

bool SameCamera(const Camera& a, const Camera& b) {
  return a.ModelName() == b.ModelName() && a.width == b.width && a.height == b.height &&
         a.fx == b.fx && a.fy == b.fy && a.cx == b.cx && a.cy == b.cy && a.k1 == b.k1 &&
         a.k2 == b.k2 && a.p1 == b.p1 && a.p2 == b.p2 && a.k3 == b.k3 && a.k4 == b.k4;
}

std::string Describe(const Camera& c) {
  std::ostringstream out;
  out << c.ModelName() << " " << c.width << "x" << c.height << " fx " << c.fx << " fy "
      << c.fy << " cx " << c.cx << " cy " << c.cy;
  return out.str();
}

// The camera of `db` equal to `camera`.
std::optional<camera_t> FindCamera(const Database& db, const Camera& camera) {
  for (const auto& [id, c] : db.ReadCameras()) {
    if (SameCamera(c, camera)) return id;
  }
  return std::nullopt;
}

}  // namespace

map_t CheckBaseMap(const Database& base, map_t map_id, const Camera& camera,
                   const std::string& camera_source, const SlamdbConfig& config) {
  const std::optional<RunInfo> run = base.ReadRun();
  if (!run) throw InputError(base.path() + ": holds no run");
  if (run->finished_at.empty()) {
    throw InputError(base.path() + ": its run has not finished (finish it with "
                     "slamdb_run --resume first)");
  }
  SlamdbConfig base_config;
  ApplyConfigYaml(run->config_yaml, base.path() + " (runs.config_yaml)", &base_config);
  if (base_config.features.num_levels != config.features.num_levels ||
      base_config.features.scale_factor != config.features.scale_factor) {
    std::ostringstream out;
    out << base.path() << ": its map has " << base_config.features.num_levels
        << " pyramid levels at scale " << base_config.features.scale_factor
        << ", the run's config " << config.features.num_levels << " at "
        << config.features.scale_factor;
    throw InputError(out.str());
  }
  if (!FindCamera(base, camera)) {
    const auto cameras = base.ReadCameras();
    throw InputError(base.path() + ": its camera (" +
                     (cameras.empty() ? std::string("none") : Describe(cameras.front().second)) +
                     ") is not the run's (" + Describe(camera) + ", " + camera_source + ")");
  }
  std::map<map_t, int> keyframes = KeyframesPerMap(base);
  if (map_id == kInvalidMapId) {
    for (const auto& [id, n] : keyframes) {
      if (n > 0 && (map_id == kInvalidMapId || n > keyframes[map_id])) map_id = id;
    }
    if (map_id == kInvalidMapId) throw InputError(base.path() + ": holds no map with keyframes");
    return map_id;
  }
  const auto it = keyframes.find(map_id);
  if (it == keyframes.end()) {
    throw InputError(base.path() + ": holds no map " + std::to_string(map_id));
  }
  if (it->second == 0) {
    throw InputError(base.path() + ": map " + std::to_string(map_id) + " has no keyframes");
  }
  return map_id;
}

namespace {

// The --db-profile table: one line per statement that ran (SQL cut to 64
// characters), then the pages the connection wrote.
void PrintDatabaseProfile(const Database& db, const StageTimes& stages) {
  const double frames = std::max<double>(1, static_cast<double>(stages.frames));
  const double keyframes = std::max<double>(1, static_cast<double>(stages.mapping_keyframes));
  std::printf("database profile (%lld frames, %lld keyframe proposals): per statement, "
              "executions per frame and per keyframe, rows changed per frame, KB bound per "
              "frame, step ms per frame, total step ms\n",
              static_cast<long long>(stages.frames),
              static_cast<long long>(stages.mapping_keyframes));
  std::printf("  %-64s %8s %8s %9s %9s %8s %9s\n", "statement", "exec/fr", "exec/kf",
              "rows/fr", "KB/fr", "ms/fr", "ms");
  double total_ms = 0;
  for (const StatementProfile& p : db.StatementProfiles()) {
    total_ms += p.step_ms;
    std::printf("  %-64.64s %8.2f %8.1f %9.1f %9.2f %8.3f %9.1f\n", p.sql.c_str(),
                p.executions / frames, p.executions / keyframes, p.rows_changed / frames,
                p.bytes_bound / frames / 1e3, p.step_ms / frames, p.step_ms);
  }
  const double page_kb = static_cast<double>(db.PageSize()) / 1e3;
  std::printf("  all statements %.3f ms per frame (writer %.3f, of it CPU %.3f); pages "
              "written %lld (%.1f KB per frame, pages of %.0f bytes)\n",
              total_ms / frames, stages.db_write_ms / frames, stages.db_write_cpu_ms / frames,
              static_cast<long long>(db.PagesWritten()),
              db.PagesWritten() * page_kb / frames, page_kb * 1e3);
  if (stages.db_checkpoints > 0) {
    std::printf("  WAL checkpoints on their own thread: %lld, %.3f ms per frame\n",
                static_cast<long long>(stages.db_checkpoints), stages.db_checkpoint_ms / frames);
  }
}

}  // namespace

StageTimes RunSequence(const Dataset& dataset, const Camera& camera,
                       const SlamdbConfig& config, const RunInfo& run,
                       const std::string& db_path,
                       const SequenceRunOptions& options) {
  const bool base_map = !options.base_map.empty();
  THROW_CHECK(!(base_map && options.resume));
  if (base_map) CopyDatabase(options.base_map, db_path);
  camera_t camera_id = 1;
  if (!options.resume && !base_map) {
    // The file appears with its runs and cameras rows (a run killed at its
    // start leaves no database without them).
    Database::CreateWith(db_path, [&](Database& d) {
      d.WriteRun(run);
      camera_id = d.WriteCamera(camera);
    });
  }
  Database db(db_path, Database::Mode::kReadWrite);
  if (const char* crash_at = std::getenv("SLAMDB_TEST_CRASH_AT")) {
    db.SetCrashPointForTesting(crash_at);
  }
  size_t first = 0;
  std::optional<ResumePoint> resume;
  if (options.resume) {
    resume = FindResumePoint(db, config);
    first = resume->next_frame;
    const std::optional<camera_t> id = FindCamera(db, camera);
    THROW_CHECK(id.has_value());
    camera_id = *id;
  } else if (base_map) {
    RunInfo next = run;
    next.run_id = db.run_id() + 1;
    db.WriteRun(next);
    const std::optional<camera_t> id = FindCamera(db, camera);
    THROW_CHECK_MSG(id.has_value(), "CheckBaseMap was not called");
    camera_id = *id;
    resume = StartInMap(db, options.base_map_id, config);
    THROW_CHECK(resume->map.has_value());
    EventRecord e;
    e.type = EventType::kMapLoaded;
    e.map_id = options.base_map_id;
    e.detail = "map " + std::to_string(options.base_map_id) + " of " + options.base_map +
               " (" + std::to_string(resume->map->NumKeyframes()) + " keyframes, " +
               std::to_string(resume->map->NumPoints()) + " points)";
    db.WriteEvent(e);
  }
  // Frame ids go on after an earlier run's (slamdb_run --map).
  const frame_t first_id = db.FirstFrameId();
  StageTimes stages;
  {
    SlamSystemOptions system = options.system;
    system.wait_for_mapping = !options.realtime;
    SlamSystem slam(config, camera, camera_id, system, &db);
    if (resume && resume->map) {
      slam.Resume(std::move(*resume->map), std::move(resume->other_maps),
                  first_id + static_cast<frame_t>(first) - 1, resume->next_point_id,
                  resume->next_map_id);
    }
    const size_t n = options.max_frames > 0
                         ? std::min(options.max_frames, dataset.frames.size())
                         : dataset.frames.size();
    // Threaded mode decodes ahead in a thread of its own (the tracker never
    // waits for a JPEG); sequential mode reads each image when its frame is
    // due, in the one thread.
    std::optional<ImagePrefetcher> prefetcher;
    FrameReader reader;
    if (!options.system.sequential) {
      std::vector<std::string> paths;
      for (size_t i = first; i < n; ++i) paths.push_back(dataset.ImagePath(i));
      prefetcher.emplace(std::move(paths), kPrefetchFrames);
    }
    const Timer elapsed;
    const auto start = std::chrono::steady_clock::now();
    for (size_t i = first; i < n; ++i) {
      const DatasetFrame& f = dataset.frames[i];
      if (options.realtime) {
        const auto due =
            start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                        std::chrono::duration<double>(f.timestamp -
                                                      dataset.frames[first].timestamp));
        std::this_thread::sleep_until(due);
      }
      FrameImage image = prefetcher ? prefetcher->Next()
                                    : ReadFrameImage(&reader, dataset.ImagePath(i));
      slam.ProcessFrame(first_id + static_cast<frame_t>(i), f.timestamp, f.image_path,
                        dataset.ImagePath(i), std::move(image));
      if (options.on_frame) {
        RunProgress p;
        p.frames_done = i + 1 - first;
        p.frames_total = n - first;
        p.elapsed_s = elapsed.ElapsedSeconds();
        p.counts = slam.Counts();
        options.on_frame(p);
      }
    }
    slam.Finish();
    stages = slam.Times();
    if (options.print_db_profile) PrintDatabaseProfile(db, stages);
    db.FinishWriting();
  }
  return stages;
}

}  // namespace slamdb
