#include "app/run_sequence.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <thread>
#include <vector>

#include "app/map_loader.h"
#include "io/image.h"
#include "util/check.h"
#include "util/timer.h"

namespace slamdb {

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

void PrepareRun(const Dataset& dataset, const Camera& camera,
                const std::string& camera_source, SlamdbConfig* config) {
  if (!dataset.frames.empty()) {
    cv::Mat first;
    std::string error;
    if (ReadGreyImage(dataset.ImagePath(0), &first, &error) &&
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
  size_t next_frame = 0;
  std::optional<Map> map;  // Of the last tracked frame; none before a map.
  point3d_t next_point_id = 0;
  map_t next_map_id = 0;
};

// Where an unfinished run in `db` goes on. Throws InputError for a finished
// run or a run with no frames to continue from.
ResumePoint FindResumePoint(Database& db, const SlamdbConfig& config) {
  const std::optional<RunInfo> run = db.ReadRun();
  if (!run) throw InputError(db.path() + ": holds no run");
  if (!run->finished_at.empty()) {
    throw InputError(db.path() + ": the run finished at " + run->finished_at +
                     "; nothing to resume");
  }
  ResumePoint r;
  const std::vector<FrameRow> rows = db.ReadFrames();
  r.next_frame = rows.size();
  map_t map_id = kInvalidMapId;
  for (auto it = rows.rbegin(); it != rows.rend(); ++it) {
    if (it->status == FrameStatus::kTracked && it->map_id != kInvalidMapId) {
      map_id = it->map_id;
      break;
    }
  }
  for (const MapRecord& m : db.ReadMaps()) {
    r.next_map_id = std::max<map_t>(r.next_map_id, m.map_id + 1);
  }
  for (const MapPointRecord& p : db.ReadMapPoints()) {
    r.next_point_id = std::max<point3d_t>(r.next_point_id, p.point_id + 1);
  }
  if (map_id != kInvalidMapId) {
    std::vector<double> scale_factors(config.features.num_levels, 1.0);
    for (size_t l = 1; l < scale_factors.size(); ++l) {
      scale_factors[l] = scale_factors[l - 1] * config.features.scale_factor;
    }
    Map map = LoadMap(db, map_id, scale_factors);
    if (map.NumKeyframes() > 0) r.map = std::move(map);
  }
  EventRecord e;
  e.type = EventType::kResume;
  e.frame_id = rows.empty() ? kInvalidFrameId : rows.back().frame_id;
  e.map_id = r.map ? map_id : kInvalidMapId;
  e.detail = "resumed after " + std::to_string(rows.size()) + " committed frames" +
             (r.map ? ", relocalizing in map " + std::to_string(map_id) : "");
  db.WriteEvent(e);
  return r;
}

}  // namespace

StageTimes RunSequence(const Dataset& dataset, const Camera& camera,
                       const SlamdbConfig& config, const RunInfo& run,
                       const std::string& db_path,
                       const SequenceRunOptions& options) {
  Database db(db_path, options.resume ? Database::Mode::kReadWrite
                                      : Database::Mode::kCreate);
  camera_t camera_id = 1;
  size_t first = 0;
  std::optional<ResumePoint> resume;
  if (options.resume) {
    resume = FindResumePoint(db, config);
    first = resume->next_frame;
  } else {
    db.WriteRun(run);
    camera_id = db.WriteCamera(camera);
  }
  StageTimes stages;
  {
    SlamSystem slam(config, camera, camera_id, options.system, &db);
    if (resume && resume->map) {
      slam.Resume(std::move(*resume->map), static_cast<frame_t>(first) - 1,
                  resume->next_point_id, resume->next_map_id);
    }
    const size_t n = options.max_frames > 0
                         ? std::min(options.max_frames, dataset.frames.size())
                         : dataset.frames.size();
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
      slam.ProcessFrame(static_cast<frame_t>(i), f.timestamp, f.image_path,
                        dataset.ImagePath(i));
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
    db.FinishWriting();
  }
  return stages;
}

}  // namespace slamdb
