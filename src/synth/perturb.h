// slamdb_perturb: a copy of a real sequence with the failures a monocular
// tracker must survive (standby, pure rotation, blur, darkness, noise,
// occlusion, a moving object), keeping exact ground truth.
//
// Specs are "KIND:FIRST:COUNT[:PARAM]" with FIRST an input frame index:
// - standby  (inserts COUNT frames before FIRST, copies of frame FIRST under a
//            random rotation moving no pixel more than PARAM = 0.3 px),
// - rotation (inserts COUNT frames before FIRST, frame FIRST rotated about the
//            camera centre: yaw out to PARAM = 15 degrees and back),
// - blur (Gaussian, sigma PARAM = 6 px), dark (gain PARAM = 0.15 plus noise of
//   sigma 2), noise (Gaussian, sigma PARAM = 25 grey levels), occlusion (a
//   flat grey band covering PARAM = 0.8 of the image), object (a textured
//   square of PARAM = 0.35 image widths moving across the view): these
//   replace frames FIRST..FIRST+COUNT-1, poses unchanged.
// Inserted frames are spaced at the frame period (1 / fps from camera.yaml
// when within 1% of the median timestamp step, else that median); later
// frames and their ground truth shift by the inserted duration.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "synth/progress.h"
#include "synth/warp.h"

namespace slamdb {

enum class PerturbKind {
  kStandby,
  kRotation,
  kBlur,
  kDark,
  kNoise,
  kOcclusion,
  kObject,
};

const char* PerturbKindName(PerturbKind kind);
// Standby and rotation insert frames; the others modify frames in place.
bool PerturbKindInserts(PerturbKind kind);
// The parameter's name in perturbations.json ("jitter_px", "deg", ...).
const char* PerturbParamName(PerturbKind kind);

struct PerturbSpec {
  PerturbKind kind = PerturbKind::kBlur;
  int first = 0;
  int count = 0;
  double param = 0;  // The kind's default when the spec has none.
  std::string text;  // As given, for messages.
};

// Parses "KIND:FIRST:COUNT[:PARAM]". Throws InputError
// "perturbation spec 'TEXT': PROBLEM" (unknown kind, non-integer FIRST,
// COUNT < 1, parameter out of its range, ...).
PerturbSpec ParsePerturbSpec(const std::string& text);

// Checks specs against a sequence of `num_frames` input frames: in-place
// ranges inside the sequence, insertion points on an existing frame, no two
// ranges overlapping (an insertion may sit just before an in-place range, not
// inside one; two insertions may not share a frame). Throws InputError
// naming the spec.
void ValidatePerturbSpecs(const std::vector<PerturbSpec>& specs,
                          int num_frames);

// One output frame of the plan.
struct PlannedFrame {
  int source_index = 0;  // Input frame it shows (or is synthesized from).
  int spec = -1;         // Index into the specs, -1 when untouched.
  int step = 0;          // Position within its spec's frames.
  double timestamp = 0;  // Output timestamp (microsecond-rounded).
};

// Output frames in order, for validated specs. Inserted frames before input
// frame F take timestamps t_F + shift + k * period (k < COUNT); input frame
// i then shows at t_i + shift_i, shift_i = period * (frames inserted before
// it).
std::vector<PlannedFrame> PlanPerturbation(
    const std::vector<PerturbSpec>& specs,
    const std::vector<double>& input_timestamps, double period);

// Output timestamp of input time `t` shifted by `shift`: rounded to the
// microsecond (rgb.txt precision) so frames and ground truth agree exactly.
double ShiftedTimestamp(double t, double shift);

// The rotation of rotation frame `step` of `count`: a yaw about the camera
// y axis proportional to (1 - cos(2 pi s)) / 2, s = (step + 1) / (count + 1),
// scaled so that the largest step is exactly `deg`; returned as src_from_out
// (world_from_out = world_from_src * it).
Eigen::Quaterniond RotationSegmentRotation(double deg, int step, int count);

// A random small rotation (src_from_out) about a random axis whose largest
// pixel motion (RotationWarper::MaxDisplacementPx) is between 0.3 and 0.95
// times `jitter_px`, never above it. Identity for jitter_px == 0.
Eigen::Quaterniond StandbyJitterRotation(const RotationWarper& warper,
                                         double jitter_px, uint64_t seed);

// In-place degradations of CV_8UC1 images; deterministic for a seed.
cv::Mat ApplyBlur(const cv::Mat& image, double sigma_px);
cv::Mat ApplyDark(const cv::Mat& image, double gain, uint64_t seed);
cv::Mat ApplyNoise(const cv::Mat& image, double sigma, uint64_t seed);
// A flat grey band of round(fraction * width) columns from the left edge.
cv::Mat ApplyOcclusion(const cv::Mat& image, double fraction);
// `texture` (square, CV_8UC1) pasted centred at x = -s/2 + (w + s) *
// progress, y = h / 2, s = texture.cols; progress in [0, 1].
cv::Mat ApplyObject(const cv::Mat& image, const cv::Mat& texture,
                    double progress);

struct PerturbOptions {
  std::string input_dir;
  std::string output_dir;
  std::vector<std::string> specs;
  uint64_t seed = 0;
  int max_frames = 0;  // Keep only the first N input frames; 0 = all.
  bool overwrite = false;
  std::string command_line;  // Recorded in README.txt.

  bool Check() const { return max_frames >= 0; }
};

struct PerturbResult {
  int input_frames = 0;
  int output_frames = 0;
  int degraded_frames = 0;
};

// Reads the input (OpenDataset: rgb.txt layout with camera.yaml; ground truth
// optional), writes the perturbed sequence with perturbations.json into
// output_dir atomically. Throws InputError for bad specs (naming the spec),
// unreadable inputs (naming the file) or an existing output.
PerturbResult PerturbSequence(const PerturbOptions& options,
                              const ProgressCallback& progress = {});

}  // namespace slamdb
