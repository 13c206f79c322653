#include "export/colmap_check.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <unordered_map>
#include <utility>

#include <Eigen/SVD>

#include "geometry/align.h"
#include "util/windows.h"
#include "util/check.h"

namespace slamdb {
namespace {

// Camera centres whose RMS spread is below this fraction of their centroid's
// norm are all equal (rounding noise): no scale (as geometry/align.cc).
constexpr double kMinRelativeSpread = 1e-12;

bool IsPosed(const FrameRow& frame) {
  return (frame.status == FrameStatus::kTracked || frame.status == FrameStatus::kRecovered) &&
         frame.cam_from_world.has_value();
}

Eigen::Vector3d CenterOf(const Rigid3d& cam_from_world) {
  return cam_from_world.Inverse().translation;
}

// A frame posed by both in one (model, map) pair.
struct CommonFrame {
  size_t frame_index = 0;  // Into the frames sorted by frame id.
  Eigen::Vector3d slamdb_center;
  Eigen::Quaterniond slamdb_world_from_cam;
  Eigen::Vector3d colmap_center;
  Eigen::Quaterniond colmap_world_from_cam;
};

// slamdb_from_colmap fitted to the frames `use` (see the header).
std::optional<Sim3d> Fit(const std::vector<CommonFrame>& common, const std::vector<size_t>& use) {
  if (use.size() < 2) return std::nullopt;
  Eigen::Matrix3d rotation_sum = Eigen::Matrix3d::Zero();
  Eigen::Vector3d colmap_mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d slamdb_mean = Eigen::Vector3d::Zero();
  for (const size_t i : use) {
    rotation_sum += (common[i].slamdb_world_from_cam * common[i].colmap_world_from_cam.conjugate())
                        .toRotationMatrix();
    colmap_mean += common[i].colmap_center;
    slamdb_mean += common[i].slamdb_center;
  }
  const double n = static_cast<double>(use.size());
  colmap_mean /= n;
  slamdb_mean /= n;
  // The rotation closest to the sum (chordal L2 mean), a proper rotation.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(rotation_sum,
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d signs = Eigen::Vector3d::Ones();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) signs(2) = -1;
  const Eigen::Matrix3d rotation = svd.matrixU() * signs.asDiagonal() * svd.matrixV().transpose();
  // Least-squares scale given the rotation.
  double colmap_spread = 0, slamdb_spread = 0, dot = 0;
  for (const size_t i : use) {
    const Eigen::Vector3d x = common[i].colmap_center - colmap_mean;
    const Eigen::Vector3d y = common[i].slamdb_center - slamdb_mean;
    colmap_spread += x.squaredNorm();
    slamdb_spread += y.squaredNorm();
    dot += y.dot(rotation * x);
  }
  const auto spread = [n](double sum_sq, const Eigen::Vector3d& mean) {
    return sum_sq > 0 && std::sqrt(sum_sq / n) > kMinRelativeSpread * mean.norm();
  };
  if (!spread(colmap_spread, colmap_mean) || !spread(slamdb_spread, slamdb_mean)) {
    return std::nullopt;
  }
  Sim3d slamdb_from_colmap;
  slamdb_from_colmap.rotation = Eigen::Quaterniond(rotation).normalized();
  slamdb_from_colmap.scale = dot / colmap_spread;
  if (!(slamdb_from_colmap.scale > 0)) {
    // The centres contradict the orientations: align the centres alone.
    std::vector<Eigen::Vector3d> src, dst;
    for (const size_t i : use) {
      src.push_back(common[i].colmap_center);
      dst.push_back(common[i].slamdb_center);
    }
    return AlignPointSets(src, dst, AlignmentType::kSim3);
  }
  slamdb_from_colmap.translation =
      slamdb_mean - slamdb_from_colmap.scale * (slamdb_from_colmap.rotation * colmap_mean);
  return slamdb_from_colmap;
}

double PositionError(const Sim3d& slamdb_from_colmap, const CommonFrame& c) {
  return (slamdb_from_colmap * c.colmap_center - c.slamdb_center).norm();
}

double RotationError(const Sim3d& slamdb_from_colmap, const CommonFrame& c) {
  return RotationAngleDeg(slamdb_from_colmap.rotation * c.colmap_world_from_cam,
                          c.slamdb_world_from_cam);
}

// The robust fit described in the header; `inliers` gets the frames used.
std::optional<Sim3d> RobustFit(const std::vector<CommonFrame>& common, double trajectory_length,
                               const ColmapCheckOptions& options, std::vector<size_t>* inliers) {
  std::vector<size_t> use(common.size());
  for (size_t i = 0; i < use.size(); ++i) use[i] = i;
  std::optional<Sim3d> fit = Fit(common, use);
  if (!fit) return std::nullopt;
  const size_t min_inliers =
      std::max(static_cast<size_t>(options.min_common_frames), (common.size() + 1) / 2);
  const double bound = options.max_position_rel * trajectory_length;
  for (int iteration = 0; iteration < kMaxRealignments; ++iteration) {
    std::vector<size_t> within;
    for (size_t i = 0; i < common.size(); ++i) {
      if (PositionError(*fit, common[i]) <= bound &&
          RotationError(*fit, common[i]) <= options.max_rotation_deg) {
        within.push_back(i);
      }
    }
    if (within.size() < min_inliers || within == use) break;
    const std::optional<Sim3d> refit = Fit(common, within);
    if (!refit) break;
    fit = refit;
    use = std::move(within);
  }
  *inliers = std::move(use);
  return fit;
}

// The window scales of aligned pair `a` (see the header); `common` in any
// order, its frame_index into `sorted`.
void ComputeWindowScales(const std::vector<CommonFrame>& common,
                         const std::vector<FrameRow>& sorted, const ColmapCheckOptions& options,
                         MapAlignment* a) {
  std::vector<size_t> order(common.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&common](size_t x, size_t y) {
    return common[x].frame_index < common[y].frame_index;
  });
  for (const IndexSpan& span :
       WindowSpans(order.size(), static_cast<size_t>(options.window_frames))) {
    const size_t first = span.first, count = span.count;
    const std::vector<size_t> use(order.begin() + first, order.begin() + first + count);
    ColmapWindowScale window;
    window.first_frame = sorted[common[use.front()].frame_index].frame_id;
    window.last_frame = sorted[common[use.back()].frame_index].frame_id;
    window.frames = static_cast<int>(count);
    const std::optional<Sim3d> fit = Fit(common, use);
    if (fit && fit->scale > 0) {
      window.scale = fit->scale;
      window.relative_scale = a->slamdb_from_colmap->scale / fit->scale;
    }
    a->windows.push_back(window);
  }
  int scaled = 0;
  for (const ColmapWindowScale& window : a->windows) {
    if (!window.relative_scale) continue;
    ++scaled;
    const double r = *window.relative_scale;
    if (!a->min_relative_scale || r < *a->min_relative_scale) a->min_relative_scale = r;
    if (!a->max_relative_scale || r > *a->max_relative_scale) a->max_relative_scale = r;
  }
  if (scaled >= 2) a->scale_ratio = *a->max_relative_scale / *a->min_relative_scale;
}

// The verdict of the whole comparison (see the header).
ColmapCheckVerdict OverallVerdict(const ColmapCheckResult& r, const ColmapCheckOptions& options) {
  if (r.disagree > 0 || (r.scale_ratio && *r.scale_ratio > options.max_scale_ratio)) {
    return ColmapCheckVerdict::kDisagrees;
  }
  if (r.agree > 0 && r.scale_ratio) return ColmapCheckVerdict::kAgrees;
  return ColmapCheckVerdict::kInconclusive;
}

// Summed distance between consecutive posed frames of each map (frame id
// order; `frames` is sorted by frame id).
std::map<map_t, double> TrajectoryLengths(const std::vector<FrameRow>& frames) {
  std::map<map_t, double> length;
  std::map<map_t, Eigen::Vector3d> last;
  for (const FrameRow& f : frames) {
    if (!IsPosed(f)) continue;
    const Eigen::Vector3d c = CenterOf(*f.cam_from_world);
    auto it = last.find(f.map_id);
    if (it == last.end()) {
      length[f.map_id] = 0;
      last.emplace(f.map_id, c);
    } else {
      length[f.map_id] += (c - it->second).norm();
      it->second = c;
    }
  }
  return length;
}

}  // namespace

const char* ToString(ColmapVerdict verdict) {
  switch (verdict) {
    case ColmapVerdict::kAgrees:
      return "agrees";
    case ColmapVerdict::kDisagrees:
      return "disagrees";
    case ColmapVerdict::kNotRegistered:
      return "not_registered";
    case ColmapVerdict::kNotAligned:
      return "not_aligned";
    case ColmapVerdict::kNotPosed:
      return "not_posed";
  }
  return "?";
}

const char* ToString(ColmapCheckVerdict verdict) {
  switch (verdict) {
    case ColmapCheckVerdict::kAgrees:
      return "agrees";
    case ColmapCheckVerdict::kDisagrees:
      return "disagrees";
    case ColmapCheckVerdict::kInconclusive:
      return "inconclusive";
  }
  return "?";
}

std::optional<DisagreementStats> ComputeDisagreementStats(std::vector<double> values) {
  if (values.empty()) return std::nullopt;
  DisagreementStats s;
  s.count = static_cast<int>(values.size());
  double sum = 0;
  for (const double v : values) {
    sum += v;
    s.max = std::max(s.max, v);
  }
  s.mean = sum / static_cast<double>(values.size());
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  s.median = values[mid];
  if (values.size() % 2 == 0) {
    s.median = 0.5 * (s.median + *std::max_element(values.begin(), values.begin() + mid));
  }
  return s;
}

void StatusCounts::Add(FrameStatus status) {
  switch (status) {
    case FrameStatus::kTracked:
      ++tracked;
      break;
    case FrameStatus::kRecovered:
      ++recovered;
      break;
    case FrameStatus::kLost:
      ++lost;
      break;
    case FrameStatus::kUnrecoverable:
      ++unrecoverable;
      break;
  }
}

Rigid3d ColmapCamFromWorld(const ColmapImage& image) {
  return Rigid3d(Eigen::Quaterniond(image.qvec(0), image.qvec(1), image.qvec(2), image.qvec(3)),
                 image.tvec);
}

std::string FormatIdRanges(std::vector<frame_t> ids) {
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  std::ostringstream s;
  for (size_t i = 0; i < ids.size();) {
    size_t j = i;
    while (j + 1 < ids.size() && ids[j + 1] == ids[j] + 1) ++j;
    if (i > 0) s << ", ";
    s << ids[i];
    if (j > i) s << "-" << ids[j];
    i = j + 1;
  }
  return s.str();
}

ColmapCheckResult CompareWithColmap(const std::vector<FrameRow>& frames,
                                    const std::vector<NamedColmapModel>& models,
                                    const ColmapCheckOptions& options) {
  THROW_CHECK(options.Check());
  std::vector<size_t> order(frames.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&frames](size_t a, size_t b) { return frames[a].frame_id < frames[b].frame_id; });
  std::vector<FrameRow> sorted;
  sorted.reserve(frames.size());
  for (const size_t i : order) sorted.push_back(frames[i]);

  ColmapCheckResult result;
  std::unordered_map<std::string, size_t> index_of_name;
  for (size_t i = 0; i < sorted.size(); ++i) {
    const FrameRow& f = sorted[i];
    THROW_CHECK_MSG(i == 0 || sorted[i - 1].frame_id != f.frame_id,
                    "frame " << f.frame_id << " twice");
    THROW_CHECK_MSG(index_of_name.emplace(f.image_path, i).second,
                    "two frames with image_path " << f.image_path);
    FrameComparison c;
    c.frame_id = f.frame_id;
    c.image_path = f.image_path;
    c.status = f.status;
    c.posed_by_slamdb = IsPosed(f);
    c.map_id = c.posed_by_slamdb ? f.map_id : kInvalidMapId;
    c.verdict = c.posed_by_slamdb ? ColmapVerdict::kNotRegistered : ColmapVerdict::kNotPosed;
    result.frames.push_back(c);
    result.slamdb.Add(f.status);
  }
  const std::map<map_t, double> lengths = TrajectoryLengths(sorted);

  // Per frame: the models registering it, with the pair's common count when
  // the pair is aligned (-1 when not).
  struct Candidate {
    int model_index;
    int aligned_common;
    double rotation_deg, position, position_rel;
    bool inlier;
  };
  std::vector<std::vector<Candidate>> candidates(sorted.size());
  std::vector<bool> registered(sorted.size(), false);

  for (size_t m = 0; m < models.size(); ++m) {
    ModelComparison mc;
    mc.name = models[m].name;
    mc.images = static_cast<int>(models[m].model.images.size());
    std::map<map_t, std::vector<CommonFrame>> common_of_map;
    for (const ColmapImage& image : models[m].model.images) {
      const auto it = index_of_name.find(image.name);
      if (it == index_of_name.end()) {
        ++mc.unknown_images;
        continue;
      }
      const size_t fi = it->second;
      registered[fi] = true;
      const FrameRow& f = sorted[fi];
      if (!IsPosed(f)) {
        ++mc.slamdb_unposed;
        candidates[fi].push_back({static_cast<int>(m), -1, 0, 0, 0, false});
        continue;
      }
      const Rigid3d colmap_world_from_cam = ColmapCamFromWorld(image).Inverse();
      const Rigid3d slamdb_world_from_cam = f.cam_from_world->Inverse();
      common_of_map[f.map_id].push_back({fi, slamdb_world_from_cam.translation,
                                         slamdb_world_from_cam.rotation,
                                         colmap_world_from_cam.translation,
                                         colmap_world_from_cam.rotation});
    }
    for (const auto& [map_id, common] : common_of_map) {
      MapAlignment a;
      a.map_id = map_id;
      a.common_frames = static_cast<int>(common.size());
      a.trajectory_length = lengths.at(map_id);
      std::vector<size_t> inliers;
      if (a.common_frames >= options.min_common_frames) {
        a.slamdb_from_colmap = RobustFit(common, a.trajectory_length, options, &inliers);
      }
      std::vector<bool> is_inlier(common.size(), false);
      for (const size_t i : inliers) is_inlier[i] = true;
      std::vector<double> rotations, positions_rel;
      for (size_t i = 0; i < common.size(); ++i) {
        Candidate cand{static_cast<int>(m), -1, 0, 0, 0, false};
        if (a.slamdb_from_colmap) {
          cand.aligned_common = a.common_frames;
          cand.rotation_deg = RotationError(*a.slamdb_from_colmap, common[i]);
          cand.position = PositionError(*a.slamdb_from_colmap, common[i]);
          cand.position_rel = cand.position / a.trajectory_length;
          cand.inlier = is_inlier[i];
          rotations.push_back(cand.rotation_deg);
          positions_rel.push_back(cand.position_rel);
        }
        candidates[common[i].frame_index].push_back(cand);
      }
      if (a.slamdb_from_colmap) {
        a.inliers = static_cast<int>(inliers.size());
        ComputeWindowScales(common, sorted, options, &a);
        if (a.scale_ratio && (!result.scale_ratio || *a.scale_ratio > *result.scale_ratio)) {
          result.scale_ratio = a.scale_ratio;
        }
      }
      a.rotation_deg = ComputeDisagreementStats(std::move(rotations));
      a.position_rel = ComputeDisagreementStats(std::move(positions_rel));
      mc.alignments.push_back(a);
    }
    result.unknown_images += mc.unknown_images;
    result.models.push_back(std::move(mc));
  }

  std::vector<double> rotations, positions, positions_rel;
  for (size_t i = 0; i < sorted.size(); ++i) {
    FrameComparison& c = result.frames[i];
    if (registered[i]) ++result.colmap_registered;
    if (c.posed_by_slamdb && registered[i]) {
      result.both.Add(c.status);
    } else if (c.posed_by_slamdb) {
      result.only_slamdb.Add(c.status);
    } else if (registered[i]) {
      result.only_colmap.Add(c.status);
    } else {
      result.neither.Add(c.status);
    }
    if (candidates[i].empty()) continue;
    // The aligned model sharing the most frames with the map, else the first.
    const Candidate* best = &candidates[i].front();
    for (const Candidate& cand : candidates[i]) {
      if (cand.aligned_common > best->aligned_common) best = &cand;
    }
    c.model_index = best->model_index;
    if (!c.posed_by_slamdb) continue;
    if (best->aligned_common < 0) {
      c.verdict = ColmapVerdict::kNotAligned;
      continue;
    }
    c.rotation_deg = best->rotation_deg;
    c.position = best->position;
    c.position_rel = best->position_rel;
    c.alignment_inlier = best->inlier;
    const bool agrees = best->rotation_deg <= options.max_rotation_deg &&
                        best->position_rel <= options.max_position_rel;
    c.verdict = agrees ? ColmapVerdict::kAgrees : ColmapVerdict::kDisagrees;
    rotations.push_back(best->rotation_deg);
    positions.push_back(best->position);
    positions_rel.push_back(best->position_rel);
  }
  result.rotation_deg = ComputeDisagreementStats(std::move(rotations));
  result.position = ComputeDisagreementStats(std::move(positions));
  result.position_rel = ComputeDisagreementStats(std::move(positions_rel));

  for (const FrameComparison& c : result.frames) {
    if (c.verdict == ColmapVerdict::kAgrees) ++result.agree;
    if (c.verdict == ColmapVerdict::kDisagrees) ++result.disagree;
    if (c.status != FrameStatus::kRecovered) continue;
    switch (c.verdict) {
      case ColmapVerdict::kAgrees:
        ++result.recovered_agree;
        break;
      case ColmapVerdict::kDisagrees:
        ++result.recovered_disagree;
        break;
      case ColmapVerdict::kNotRegistered:
        ++result.recovered_not_registered;
        break;
      case ColmapVerdict::kNotAligned:
        ++result.recovered_not_aligned;
        break;
      case ColmapVerdict::kNotPosed:
        break;
    }
  }
  result.verdict = OverallVerdict(result, options);
  return result;
}

}  // namespace slamdb
