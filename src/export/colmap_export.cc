#include "export/colmap_export.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <set>

#include "geometry/rigid3.h"
#include "util/check.h"
#include "util/output_path.h"

namespace slamdb {
namespace {

using Coordinates = ColmapExportOptions::Coordinates;

// A slamdb camera with what COLMAP gets of it.
struct ExportCamera {
  Camera camera;
  ColmapCamera colmap;
};

// What the models need of a frame once its row has been exported.
struct ExportFrame {
  FrameRow row;
  uint32_t image_id = 0;
  std::vector<Eigen::Vector2d> pixels;  // Keypoints, COLMAP convention.
};

bool IsPosed(const FrameRow& row) {
  return row.cam_from_world.has_value() &&
         (row.status == FrameStatus::kTracked || row.status == FrameStatus::kRecovered);
}

std::map<camera_t, ExportCamera> ExportCameras(const Database& db, Coordinates coordinates) {
  std::map<camera_t, ExportCamera> cameras;
  for (const auto& [id, camera] : db.ReadCameras()) {
    cameras[id] = {camera, ToColmapCamera(camera, id, coordinates)};
  }
  return cameras;
}

// COLMAP keys images by name and its text format splits lines at spaces.
void CheckFrames(const Database& db, const std::vector<FrameRow>& frames,
                 const std::map<camera_t, ExportCamera>& cameras) {
  std::map<std::string, frame_t> frame_of_name;
  for (const FrameRow& f : frames) {
    const std::string what = db.path() + ": frame " + std::to_string(f.frame_id);
    if (!cameras.count(f.camera_id)) {
      throw InputError(what + ": unknown camera " + std::to_string(f.camera_id));
    }
    if (f.image_path.empty() || f.image_path.find_first_of(" \t\r\n") != std::string::npos) {
      throw InputError(what + ": image_path '" + f.image_path +
                       "' is empty or has whitespace, which COLMAP's model files cannot hold");
    }
    const auto [it, added] = frame_of_name.emplace(f.image_path, f.frame_id);
    if (!added) {
      throw InputError(what + " has the image_path of frame " + std::to_string(it->second) + " ('" +
                       f.image_path + "'); COLMAP needs one image per name");
    }
  }
}

// The maps to export, in id order.
std::vector<map_t> SelectedMaps(const Database& db, map_t wanted) {
  std::vector<map_t> ids;
  for (const MapRecord& m : db.ReadMaps()) ids.push_back(m.map_id);
  if (wanted == kInvalidMapId) return ids;
  if (std::find(ids.begin(), ids.end(), wanted) == ids.end()) {
    std::string list;
    for (map_t id : ids) list += (list.empty() ? "" : ", ") + std::to_string(id);
    throw InputError(db.path() + ": no map " + std::to_string(wanted) +
                     " (its maps: " + (list.empty() ? "none" : list) + ")");
  }
  return {wanted};
}

// Writes the frame's images, keypoints and descriptors rows; hands back its
// stored matches.
ExportFrame WriteImageRows(const Database& db, const FrameRow& row, const ExportCamera& camera,
                           const ColmapExportOptions& options, ColmapDatabase* out,
                           std::vector<FrameMatches>* matches) {
  std::optional<FrameRecord> record = db.ReadFrameRecord(row.frame_id);
  THROW_CHECK(record.has_value());
  ExportFrame frame;
  frame.row = row;
  frame.image_id = ColmapImageIdOf(row.frame_id);
  out->WriteImage({frame.image_id, row.image_path, camera.colmap.camera_id});
  std::vector<ColmapKeypoint> keypoints;
  keypoints.reserve(record->keypoints.size());
  frame.pixels.reserve(record->keypoints.size());
  for (const Keypoint& k : record->keypoints) {
    keypoints.push_back(ToColmapKeypoint(k, options));
    frame.pixels.push_back(ToColmapPixel(k, options.coordinates));
  }
  out->WriteKeypoints(frame.image_id, keypoints);
  out->WriteDescriptors(frame.image_id, record->keypoints.size(), kDescriptorBytes,
                        record->descriptors);
  *matches = std::move(record->frame_matches);
  return frame;
}

// Keypoint `idx` of `frame` as a COLMAP point2D index; throws when the row
// refers to a keypoint the frame does not have.
uint32_t Point2dIndex(const Database& db, const ExportFrame& frame, int64_t idx,
                      const std::string& context) {
  if (idx < 0 || idx >= static_cast<int64_t>(frame.pixels.size())) {
    throw InputError(db.path() + ": " + context + " refers to keypoint " + std::to_string(idx) +
                     " of frame " + std::to_string(frame.row.frame_id) + ", which has " +
                     std::to_string(frame.pixels.size()) + " keypoints");
  }
  return static_cast<uint32_t>(idx);
}

// Correspondences implied by the points that frames observe together (every
// two observers of a point), then the frames' own stored matches. The
// observations come first: they are map inliers, so they win conflicts.
ColmapPairMatches CollectPairMatches(
    const Database& db, const std::map<frame_t, ExportFrame>& frames,
    const std::vector<Observation>& observations, const std::set<point3d_t>& live_points,
    const std::map<frame_t, std::vector<FrameMatches>>& frame_matches) {
  ColmapPairMatches pairs;
  auto frame_of = [&](frame_t id, const std::string& context) -> const ExportFrame& {
    auto it = frames.find(id);
    if (it == frames.end()) {
      throw InputError(db.path() + ": " + context + " refers to frame " + std::to_string(id) +
                       ", which has no row");
    }
    return it->second;
  };
  // observations are ordered by (point_id, frame_id).
  for (size_t begin = 0; begin < observations.size();) {
    size_t end = begin;
    while (end < observations.size() &&
           observations[end].point_id == observations[begin].point_id) {
      ++end;
    }
    if (live_points.count(observations[begin].point_id)) {
      const std::string context =
          "observation of point " + std::to_string(observations[begin].point_id);
      for (size_t i = begin; i < end; ++i) {
        const ExportFrame& a = frame_of(observations[i].frame_id, context);
        const uint32_t ia = Point2dIndex(db, a, observations[i].keypoint_idx, context);
        for (size_t j = i + 1; j < end; ++j) {
          const ExportFrame& b = frame_of(observations[j].frame_id, context);
          const uint32_t ib = Point2dIndex(db, b, observations[j].keypoint_idx, context);
          pairs.Add(a.image_id, ia, b.image_id, ib);
        }
      }
    }
    begin = end;
  }
  for (const auto& [frame_id, list] : frame_matches) {
    const ExportFrame& a = frames.at(frame_id);
    for (const FrameMatches& m : list) {
      if (m.other_frame_id == frame_id) continue;
      const std::string context = "frame " + std::to_string(frame_id) + "'s " + m.kind +
                                  " matches to frame " + std::to_string(m.other_frame_id);
      const ExportFrame& b = frame_of(m.other_frame_id, context);
      for (const auto& [ka, kb] : m.pairs) {
        pairs.Add(a.image_id, Point2dIndex(db, a, ka, context), b.image_id,
                  Point2dIndex(db, b, kb, context));
      }
    }
  }
  return pairs;
}

Eigen::Matrix3d CrossMatrix(const Eigen::Vector3d& t) {
  Eigen::Matrix3d m;
  m << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  return m;
}

Eigen::Matrix3d ColmapK(const ColmapCamera& c) {
  // Every exported model starts with fx, fy, cx, cy.
  Eigen::Matrix3d k;
  k << c.params[0], 0, c.params[2], 0, c.params[1], c.params[3], 0, 0, 1;
  return k;
}

// The pair's inlier matches with, when both frames are posed in one map,
// COLMAP's calibrated geometry from slamdb's poses: cam2_from_cam1 with a
// unit translation (as COLMAP's two-view estimation gives it), E = [t]x R and
// F = K2^-T E K1^-1 (exact on undistorted pixels; on the detected keypoints
// of a distorted camera an approximation, as COLMAP's own F is there).
// Otherwise the pair is "uncalibrated" with the unknown matrices zero, as
// COLMAP stores what it did not estimate (its mapper re-estimates the
// geometry of the initial pair and ignores the config but for watermarks).
ColmapTwoViewGeometry PairGeometry(const ExportFrame& f1, const ExportFrame& f2,
                                   const std::map<camera_t, ExportCamera>& cameras,
                                   std::vector<ColmapMatch> matches) {
  ColmapTwoViewGeometry g;
  g.inlier_matches = std::move(matches);
  if (!IsPosed(f1.row) || !IsPosed(f2.row) || f1.row.map_id != f2.row.map_id) return g;
  const Rigid3d cam2_from_cam1 = *f2.row.cam_from_world * f1.row.cam_from_world->Inverse();
  Eigen::Vector3d t = cam2_from_cam1.translation;
  if (t.norm() > 0) t.normalize();
  const Eigen::Quaterniond& q = cam2_from_cam1.rotation;
  g.config = ColmapTwoViewConfig::kCalibrated;
  g.qvec = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
  g.tvec = t;
  g.E = CrossMatrix(t) * q.toRotationMatrix();
  g.F = ColmapK(cameras.at(f2.row.camera_id).colmap).inverse().transpose() * g.E *
        ColmapK(cameras.at(f1.row.camera_id).colmap).inverse();
  return g;
}

void WritePairs(const ColmapPairMatches& pairs,
                const std::map<uint32_t, const ExportFrame*>& by_image,
                const std::map<camera_t, ExportCamera>& cameras, ColmapDatabase* out,
                ColmapExportSummary* summary) {
  for (const auto& [ids, matches] : pairs.pairs()) {
    const ColmapTwoViewGeometry g =
        PairGeometry(*by_image.at(ids.first), *by_image.at(ids.second), cameras, matches);
    out->WriteMatches(ids.first, ids.second, matches);
    out->WriteTwoViewGeometry(ids.first, ids.second, g);
    ++summary->image_pairs;
    summary->calibrated_pairs += g.config == ColmapTwoViewConfig::kCalibrated;
    summary->matches += static_cast<int64_t>(matches.size());
  }
  summary->conflicting_matches = pairs.num_conflicts();
}

// The sparse model of one map. Observations are linked first come, first
// served (ordered by point, then frame); points left with fewer than two
// observations are dropped and their links undone.
ColmapModel BuildModel(map_t map_id, const std::map<frame_t, ExportFrame>& frames,
                       const std::map<point3d_t, MapPointRecord>& live_points,
                       const std::vector<Observation>& observations,
                       const std::map<camera_t, ExportCamera>& cameras,
                       const ColmapExportOptions& options, ColmapModelSummary* summary) {
  ColmapModel model;
  std::map<frame_t, size_t> image_index;
  std::set<camera_t> used_cameras;
  for (const auto& [frame_id, f] : frames) {
    if (!IsPosed(f.row) || f.row.map_id != map_id) continue;
    ColmapImage image;
    image.image_id = f.image_id;
    const Eigen::Quaterniond& q = f.row.cam_from_world->rotation;
    image.qvec = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
    image.tvec = f.row.cam_from_world->translation;
    image.camera_id = cameras.at(f.row.camera_id).colmap.camera_id;
    image.name = f.row.image_path;
    for (const Eigen::Vector2d& px : f.pixels)
      image.points2d.push_back({px, kColmapInvalidPoint3dId});
    image_index[frame_id] = model.images.size();
    model.images.push_back(std::move(image));
    used_cameras.insert(f.row.camera_id);
  }
  for (camera_t id : used_cameras) model.cameras.push_back(cameras.at(id).colmap);

  // point -> its observations that got a point2D, in frame order.
  std::map<point3d_t, std::vector<std::pair<frame_t, uint32_t>>> tracks;
  for (const Observation& o : observations) {
    auto point = live_points.find(o.point_id);
    auto image = image_index.find(o.frame_id);
    if (point == live_points.end() || point->second.map_id != map_id ||
        image == image_index.end()) {
      continue;
    }
    ColmapImage& colmap_image = model.images[image->second];
    if (o.keypoint_idx < 0 || o.keypoint_idx >= static_cast<int>(colmap_image.points2d.size())) {
      continue;  // CollectPairMatches has rejected such rows already.
    }
    ColmapPoint2D& p2d = colmap_image.points2d[o.keypoint_idx];
    if (p2d.point3d_id != kColmapInvalidPoint3dId) {
      ++summary->conflicting_observations;
      continue;
    }
    p2d.point3d_id = ColmapPoint3dIdOf(o.point_id);
    tracks[o.point_id].emplace_back(o.frame_id, static_cast<uint32_t>(o.keypoint_idx));
  }

  double error_sum = 0;  // Of the points' mean errors.
  for (const auto& [point_id, track] : tracks) {
    if (track.size() < 2) {
      ++summary->short_tracks;
      for (const auto& [frame_id, idx] : track) {
        model.images[image_index.at(frame_id)].points2d[idx].point3d_id = kColmapInvalidPoint3dId;
      }
      continue;
    }
    ColmapPoint3D point;
    point.point3d_id = ColmapPoint3dIdOf(point_id);
    point.xyz = live_points.at(point_id).position;
    point.rgb = options.point_rgb;
    double point_error = 0;
    for (const auto& [frame_id, idx] : track) {
      const ExportFrame& f = frames.at(frame_id);
      const Eigen::Vector2d projected =
          ProjectToColmapPixel(cameras.at(f.row.camera_id).camera, options.coordinates,
                               *f.row.cam_from_world * point.xyz);
      point_error += (projected - f.pixels[idx]).norm();
      point.track.push_back({f.image_id, idx});
    }
    point.error = point_error / static_cast<double>(track.size());
    error_sum += point.error;
    model.points3d.push_back(std::move(point));
  }

  summary->map_id = map_id;
  summary->images = static_cast<int>(model.images.size());
  summary->points = static_cast<int>(model.points3d.size());
  summary->observations = model.NumObservations();
  summary->mean_error_px =
      summary->points > 0 ? error_sum / static_cast<double>(summary->points) : 0;
  return model;
}

}  // namespace

uint32_t ColmapImageIdOf(frame_t frame_id) {
  THROW_CHECK_GE(frame_id, 0);
  THROW_CHECK_LT(frame_id + 1, static_cast<frame_t>(kColmapMaxImageId));
  return static_cast<uint32_t>(frame_id + 1);
}

uint64_t ColmapPoint3dIdOf(point3d_t point_id) {
  THROW_CHECK_GE(point_id, 0);
  return static_cast<uint64_t>(point_id) + 1;
}

ColmapCamera ToColmapCamera(const Camera& camera, camera_t camera_id, Coordinates coordinates) {
  THROW_CHECK_GT(camera_id, 0);
  THROW_CHECK_LE(camera_id, static_cast<camera_t>(std::numeric_limits<uint32_t>::max()));
  ColmapCamera c;
  c.camera_id = static_cast<uint32_t>(camera_id);
  c.width = static_cast<uint64_t>(camera.width);
  c.height = static_cast<uint64_t>(camera.height);
  // COLMAP's principal point is in its corner-origin pixel convention.
  c.params = {camera.fx, camera.fy, camera.cx + 0.5, camera.cy + 0.5};
  if (coordinates == Coordinates::kUndistorted || !camera.HasDistortion()) {
    c.model_id = kColmapPinhole;
  } else if (camera.IsFisheye()) {
    c.model_id = kColmapOpenCvFisheye;
    c.params.insert(c.params.end(), {camera.k1, camera.k2, camera.k3, camera.k4});
  } else if (camera.k3 == 0) {
    c.model_id = kColmapOpenCv;
    c.params.insert(c.params.end(), {camera.k1, camera.k2, camera.p1, camera.p2});
  } else {
    c.model_id = kColmapFullOpenCv;
    c.params.insert(c.params.end(),
                    {camera.k1, camera.k2, camera.p1, camera.p2, camera.k3, 0, 0, 0});
  }
  return c;
}

Eigen::Vector2d ToColmapPixel(const Keypoint& keypoint, Coordinates coordinates) {
  // In double, so the model files hold exactly slamdb's value + 0.5.
  return coordinates == Coordinates::kDetected
             ? Eigen::Vector2d(double{keypoint.raw_u} + 0.5, double{keypoint.raw_v} + 0.5)
             : Eigen::Vector2d(double{keypoint.u} + 0.5, double{keypoint.v} + 0.5);
}

ColmapKeypoint ToColmapKeypoint(const Keypoint& keypoint, const ColmapExportOptions& options) {
  const Eigen::Vector2d px = ToColmapPixel(keypoint, options.coordinates);
  const double scale = std::pow(options.scale_factor, keypoint.octave);
  const double angle = keypoint.angle_deg * M_PI / 180.0;
  ColmapKeypoint k;
  k.x = static_cast<float>(px.x());
  k.y = static_cast<float>(px.y());
  k.a11 = static_cast<float>(scale * std::cos(angle));
  k.a12 = static_cast<float>(-scale * std::sin(angle));
  k.a21 = static_cast<float>(scale * std::sin(angle));
  k.a22 = static_cast<float>(scale * std::cos(angle));
  return k;
}

Eigen::Vector2d ProjectToColmapPixel(const Camera& camera, Coordinates coordinates,
                                     const Eigen::Vector3d& point_in_camera) {
  const Eigen::Vector2d normalized = point_in_camera.head<2>() / point_in_camera.z();
  const Eigen::Vector2d px = coordinates == Coordinates::kDetected
                                 ? camera.NormalizedToImage(normalized)
                                 : camera.NormalizedToUndistorted(normalized);
  return px + Eigen::Vector2d(0.5, 0.5);
}

bool ColmapPairMatches::Add(uint32_t image_id1, uint32_t point2d_idx1, uint32_t image_id2,
                            uint32_t point2d_idx2) {
  THROW_CHECK_NE(image_id1, image_id2);
  if (image_id1 > image_id2) {
    std::swap(image_id1, image_id2);
    std::swap(point2d_idx1, point2d_idx2);
  }
  const std::pair<uint32_t, uint32_t> key(image_id1, image_id2);
  Used& used = used_[key];
  auto it = used.first_to_second.find(point2d_idx1);
  if (it != used.first_to_second.end()) {
    num_conflicts_ += it->second != point2d_idx2;
    return false;
  }
  if (used.second.count(point2d_idx2)) {
    ++num_conflicts_;
    return false;
  }
  used.first_to_second.emplace(point2d_idx1, point2d_idx2);
  used.second.insert(point2d_idx2);
  pairs_[key].emplace_back(point2d_idx1, point2d_idx2);
  return true;
}

ColmapExportSummary ExportColmap(const Database& db, const std::string& dir,
                                 const ColmapExportOptions& options) {
  THROW_CHECK(options.Check());
  const std::map<camera_t, ExportCamera> cameras = ExportCameras(db, options.coordinates);
  // Every run's frames: after slamdb_run --map the loaded map's keyframes
  // are an earlier run's rows. Those images are named runK/IMAGE_PATH, so
  // the last run's names stay the dataset's own.
  std::vector<FrameRow> rows = db.ReadFramesOfAllRuns();
  for (FrameRow& row : rows) {
    if (row.run_id != db.run_id()) {
      row.image_path = "run" + std::to_string(row.run_id) + "/" + row.image_path;
    }
  }
  CheckFrames(db, rows, cameras);
  const std::vector<map_t> maps = SelectedMaps(db, options.map_id);

  std::map<point3d_t, MapPointRecord> live_points;
  std::set<point3d_t> live_ids;
  for (MapPointRecord& p : db.ReadMapPoints()) {
    if (p.culled) continue;
    live_ids.insert(p.point_id);
    live_points.emplace(p.point_id, std::move(p));
  }
  const std::vector<Observation> observations = db.ReadObservations();

  ColmapExportSummary summary;
  std::map<frame_t, ExportFrame> frames;
  {
    ColmapDatabase out(JoinPath(dir, "database.db"), ColmapDatabase::Mode::kCreate);
    ColmapDatabase::Transaction txn(&out);
    for (const auto& [id, camera] : cameras) {
      out.WriteCamera({camera.colmap.camera_id, camera.colmap.model_id,
                       static_cast<int64_t>(camera.colmap.width),
                       static_cast<int64_t>(camera.colmap.height), camera.colmap.params, true});
    }
    summary.cameras = static_cast<int>(cameras.size());
    std::map<frame_t, std::vector<FrameMatches>> frame_matches;
    for (const FrameRow& row : rows) {
      std::vector<FrameMatches> matches;
      ExportFrame f = WriteImageRows(db, row, cameras.at(row.camera_id), options, &out, &matches);
      summary.keypoints += static_cast<int64_t>(f.pixels.size());
      frame_matches.emplace(row.frame_id, std::move(matches));
      frames.emplace(row.frame_id, std::move(f));
    }
    summary.images = static_cast<int>(frames.size());
    std::map<uint32_t, const ExportFrame*> by_image;
    for (const auto& [id, f] : frames) by_image[f.image_id] = &f;
    const ColmapPairMatches pairs =
        CollectPairMatches(db, frames, observations, live_ids, frame_matches);
    WritePairs(pairs, by_image, cameras, &out, &summary);
    txn.Commit();
  }

  const std::string sparse = JoinPath(dir, "sparse");
  std::error_code ec;
  if (!std::filesystem::create_directory(sparse, ec)) {
    throw InputError(sparse + ": cannot create folder: " + ec.message());
  }
  for (map_t map_id : maps) {
    ColmapModelSummary model_summary;
    const ColmapModel model =
        BuildModel(map_id, frames, live_points, observations, cameras, options, &model_summary);
    if (model.images.empty()) {
      summary.empty_maps.push_back(map_id);
      continue;
    }
    model_summary.dir = "sparse/" + std::to_string(summary.models.size());
    const std::string model_dir = JoinPath(dir, model_summary.dir);
    if (!std::filesystem::create_directory(model_dir, ec)) {
      throw InputError(model_dir + ": cannot create folder: " + ec.message());
    }
    WriteColmapModelText(model, model_dir);
    WriteColmapModelBinary(model, model_dir);
    summary.models.push_back(model_summary);
  }
  return summary;
}

}  // namespace slamdb
