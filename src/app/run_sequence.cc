#include "app/run_sequence.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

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

StageTimes RunSequence(const Dataset& dataset, const Camera& camera,
                       const SlamdbConfig& config, const RunInfo& run,
                       const std::string& db_path,
                       const SequenceRunOptions& options) {
  Database db(db_path, Database::Mode::kCreate);
  db.WriteRun(run);
  const camera_t camera_id = db.WriteCamera(camera);
  StageTimes stages;
  {
    SlamSystem slam(config, camera, camera_id, options.system, &db);
    const size_t n = options.max_frames > 0
                         ? std::min(options.max_frames, dataset.frames.size())
                         : dataset.frames.size();
    const Timer elapsed;
    const auto start = std::chrono::steady_clock::now();
    for (size_t i = 0; i < n; ++i) {
      const DatasetFrame& f = dataset.frames[i];
      if (options.realtime) {
        const auto due =
            start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                        std::chrono::duration<double>(f.timestamp -
                                                      dataset.frames[0].timestamp));
        std::this_thread::sleep_until(due);
      }
      slam.ProcessFrame(static_cast<frame_t>(i), f.timestamp, f.image_path,
                        dataset.ImagePath(i));
      if (options.on_frame) {
        RunProgress p;
        p.frames_done = i + 1;
        p.frames_total = n;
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
