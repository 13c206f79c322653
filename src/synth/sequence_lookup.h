// What the sequence writers (slamdb_synth, slamdb_perturb, slamdb_compose)
// share: an input sequence's frame period and its ground truth looked up by
// frame timestamp, and the images/ folder of the sequence they write.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "io/trajectory.h"

namespace slamdb {

// The frame period of a sequence with timestamps `times` (strictly
// increasing, as OpenDataset ensures) and the calibration's `fps`, if any:
// 1 / fps when it agrees with the median timestamp step within 1% (stamps
// are often rounded), else the median step. A single frame needs a finite,
// positive fps; without one this throws InputError naming `input_dir`.
// Creates `sequence_dir`/images and returns its path; InputError naming it
// when it cannot be made.
std::string CreateImagesFolder(const std::string& sequence_dir);

double FramePeriod(const std::vector<double>& times,
                   const std::optional<double>& fps,
                   const std::string& input_dir);

// The tolerance for matching a frame timestamp to a ground-truth row of a
// sequence with frame period `period`: 1 ms, or a quarter period when that
// is smaller (so that no row matches two frames).
double GroundTruthTolerance(double period);

// A sequence's ground truth (TUM, world_from_cam), sorted by timestamp and
// cut after `t_end`, looked up by timestamp within a tolerance. Immutable
// after construction; safe to share between threads.
class GroundTruthLookup {
 public:
  // Reads `path` (none when empty); throws InputError naming the file and
  // line for malformed rows (ReadTumTrajectory). Rows after `t_end` are
  // dropped.
  GroundTruthLookup(const std::string& path, double t_end, double tolerance);

  bool empty() const { return rows_.empty(); }
  // The kept rows in timestamp order.
  const std::vector<StampedPose>& rows() const { return rows_; }

  // The first row within [t - tolerance, t + tolerance], nullptr when none.
  // The pointer is valid as long as this object.
  const StampedPose* Find(double t) const;

 private:
  double tolerance_;
  std::vector<StampedPose> rows_;
};

}  // namespace slamdb
