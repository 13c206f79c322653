// Local mapping on real ORB features: the first 120 frames of kitti00_200,
// an initial map triangulated at the true poses of frames 0 and 3, then
// every second frame tracked against the map by a minimal tracker
// (projection search from a pose predicted with the true relative motion,
// motion-only BA) and handed to the mapper as a keyframe. Checks that real
// descriptors give a dense, consistent map (reprojection errors) and a
// keyframe trajectory close to the truth after Sim(3) alignment. Skipped
// when ../shared/data is absent.
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "features/features_test_util.h"
#include "features/matcher.h"
#include "features/orb_extractor.h"
#include "estimators/bundle_adjustment.h"
#include "geometry/align.h"
#include "mapping/local_mapper.h"
#include "test_paths.h"

namespace slamdb {
namespace {

struct Sequence {
  Camera camera;
  std::vector<std::string> images;
  std::vector<Rigid3d> cam_from_world;  // Ground truth per frame.
};

// rgb.txt and groundtruth.txt of kitti00_200 (one line per frame in both).
bool ReadKitti(Sequence* seq) {
  const std::string dir = std::string(SLAMDB_SHARED_DATA_DIR) + "/kitti00_200";
  std::ifstream rgb(dir + "/rgb.txt"), gt(dir + "/groundtruth.txt");
  if (!rgb || !gt) return false;
  seq->camera = test::ReadCameraYaml(dir + "/camera.yaml");
  std::string line;
  while (std::getline(rgb, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    double t;
    std::string path;
    s >> t >> path;
    seq->images.push_back(dir + "/" + path);
  }
  while (std::getline(gt, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    double t, x, y, z, qx, qy, qz, qw;
    s >> t >> x >> y >> z >> qx >> qy >> qz >> qw;
    const Rigid3d world_from_cam(Eigen::Quaterniond(qw, qx, qy, qz),
                                 Eigen::Vector3d(x, y, z));
    seq->cam_from_world.push_back(world_from_cam.Inverse());
  }
  return seq->images.size() == seq->cam_from_world.size() &&
         !seq->images.empty();
}

Keyframe ExtractKeyframe(const Sequence& seq, const OrbExtractor& orb, int i) {
  const cv::Mat grey = cv::imread(seq.images[i], cv::IMREAD_GRAYSCALE);
  auto features = std::make_shared<FrameFeatures>();
  orb.Extract(grey, seq.camera, &features->keypoints, &features->descriptors);
  Keyframe kf;
  kf.frame_id = i;
  kf.cam_from_world = seq.cam_from_world[i];
  kf.features = features;
  kf.point_ids.assign(features->size(), kInvalidPoint3dId);
  return kf;
}

// A minimal tracker: the map's points in view of the predicted pose are
// searched by projection (ORB-SLAM's SearchLocalPoints), the pose is refined
// by motion-only BA, and the inliers become the keyframe's point_ids.
// Fills `stats` (visible: points in view; found: inliers). Returns the
// number of inliers (the keyframe's pose is the refined one).
int Track(const Map& map, const MappingContext& context,
          const Rigid3d& predicted, KeyframeProposal* proposal,
          PointStatsProposal* stats) {
  Keyframe& kf = proposal->keyframe;
  std::vector<point3d_t> ids;
  for (const auto& [pid, p] : map.points()) ids.push_back(pid);
  std::sort(ids.begin(), ids.end());  // Hash order must not leak.
  std::vector<ProjectedPoint> projected;
  std::vector<point3d_t> projected_ids;
  const Eigen::Vector3d center = predicted.Inverse().translation;
  for (point3d_t pid : ids) {
    const MapPoint& p = map.point(pid);
    const Eigen::Vector3d xc = predicted * p.position;
    if (xc.z() <= 0) continue;
    const double u = context.K(0, 0) * xc.x() / xc.z() + context.K(0, 2);
    const double v = context.K(1, 1) * xc.y() / xc.z() + context.K(1, 2);
    if (!context.InImage(u, v)) continue;
    const Eigen::Vector3d ray = p.position - center;
    const double dist = ray.norm();
    if (dist < 0.8 * p.min_distance || dist > 1.2 * p.max_distance) continue;
    if (ray.dot(p.normal) < 0.5 * dist) continue;
    ProjectedPoint pp;
    pp.u = u;
    pp.v = v;
    pp.octave = context.PredictOctave(p, dist);
    pp.descriptor = p.descriptor;
    projected.push_back(pp);
    projected_ids.push_back(pid);
  }
  const KeypointGrid grid(kf.keypoints());
  std::vector<int> point_to_kp;
  ProjectionMatchOptions match_options;
  match_options.radius_factor = 8;
  SearchByProjection(projected, kf.keypoints(), kf.features->descriptors, grid,
                     match_options, &point_to_kp);
  std::vector<PoseObservation> observations;
  std::vector<size_t> which;
  for (size_t k = 0; k < projected.size(); ++k) {
    if (point_to_kp[k] < 0) continue;
    const Keypoint& kp = kf.keypoints()[point_to_kp[k]];
    PoseObservation o;
    o.uv = Eigen::Vector2d(kp.u, kp.v);
    o.point3d = map.point(projected_ids[k]).position;
    o.octave = kp.octave;
    observations.push_back(o);
    which.push_back(k);
  }
  stats->map_id = map.id();
  stats->visible = projected_ids;
  const PoseOptimizationResult r =
      OptimizePoseMotionOnly(observations, context.K, predicted);
  if (!r.success) return 0;
  kf.cam_from_world = r.cam_from_world;
  for (size_t m = 0; m < which.size(); ++m) {
    if (!r.inlier_mask[m]) continue;
    kf.point_ids[point_to_kp[which[m]]] = projected_ids[which[m]];
    stats->found.push_back(projected_ids[which[m]]);
  }
  return r.num_inliers;
}

TEST(LocalMapperRealData, KittiKeyframesTrackedAgainstTheMap) {
  Sequence seq;
  if (!ReadKitti(&seq)) GTEST_SKIP() << "kitti00_200 not found";
  OrbOptions orb_options;
  orb_options.num_features = 2000;  // ORB-SLAM's KITTI setting.
  const OrbExtractor orb(orb_options);
  const MappingContext context =
      MappingContext::Create(seq.camera, orb.ScaleFactors());
  IdSource ids;
  LocalMapper mapper(LocalMapperOptions(), seq.camera, orb.ScaleFactors(),
                     &ids);

  // Initial map: frames 0 and 3 (~2.5 m apart) at their true poses, points
  // triangulated as CreateNewMapPoints would.
  constexpr int kInitial = 3;
  InitialMapProposal init;
  init.map = Map(ids.NewMapId());
  init.map.AddKeyframe(ExtractKeyframe(seq, orb, 0));
  init.map.AddKeyframe(ExtractKeyframe(seq, orb, kInitial));
  const Keyframe& k0 = init.map.keyframe(0);
  const Keyframe& k1 = init.map.keyframe(kInitial);
  for (const KeypointPair& pair : SearchForTriangulation(k1, k0, context)) {
    const auto x = TriangulateKeypointPair(k1, pair.idx1, k0, pair.idx2,
                                           context, PointCreationOptions());
    if (!x) continue;
    MapPoint p;
    p.id = ids.NewPointId();
    p.position = *x;
    p.first_keyframe = kInitial;
    init.map.AddPoint(p);
    init.map.AddObservation(p.id, kInitial, pair.idx1);
    init.map.AddObservation(p.id, 0, pair.idx2);
  }
  ASSERT_GT(init.map.NumPoints(), 50u);
  mapper.Process(std::move(init));

  // Every second frame becomes a keyframe, its pose predicted by the true
  // relative motion from the last keyframe's estimated pose.
  int num_keyframes = 2;
  double mapping_ms = 0;
  int min_inliers = 1 << 30;
  Rigid3d last_pose = seq.cam_from_world[kInitial];
  int last = kInitial;
  std::vector<Eigen::Vector3d> estimated, truth;
  for (int i = kInitial + 2; i < 120; i += 2, ++num_keyframes) {
    const Rigid3d predicted = seq.cam_from_world[i] *
                              seq.cam_from_world[last].Inverse() * last_pose;
    KeyframeProposal proposal;
    proposal.map_id = mapper.ActiveMapId();
    proposal.keyframe = ExtractKeyframe(seq, orb, i);
    PointStatsProposal stats;
    const int inliers =
        Track(*mapper.Snapshot(), context, predicted, &proposal, &stats);
    ASSERT_GE(inliers, 30) << "lost at frame " << i;
    min_inliers = std::min(min_inliers, inliers);
    mapper.Process(stats);
    mapper.Process(std::move(proposal));
    mapping_ms += mapper.LastReport().total_ms;
    last_pose = mapper.Snapshot()->keyframe(i).cam_from_world;
    last = i;
  }
  const MapSnapshot map = mapper.Snapshot();

  // Reprojection errors of every observation, in sigmas of its octave.
  std::vector<double> errors;
  for (const auto& [pid, p] : map->points()) {
    for (const auto& [fid, kp_idx] : p.observations) {
      const Keyframe& kf = map->keyframe(fid);
      const Keypoint& kp = kf.keypoints()[kp_idx];
      const Eigen::Vector3d xc = kf.cam_from_world * p.position;
      ASSERT_GT(xc.z(), 0);
      const double du =
          context.K(0, 0) * xc.x() / xc.z() + context.K(0, 2) - kp.u;
      const double dv =
          context.K(1, 1) * xc.y() / xc.z() + context.K(1, 2) - kp.v;
      errors.push_back(
          std::sqrt((du * du + dv * dv) / context.Sigma2Of(kp.octave)));
    }
  }
  std::sort(errors.begin(), errors.end());
  for (frame_t fid : map->KeyframeIds()) {
    estimated.push_back(map->keyframe(fid).Center());
    truth.push_back(seq.cam_from_world[fid].Inverse().translation);
  }
  const std::optional<Sim3d> align = AlignPointSets(estimated, truth);
  ASSERT_TRUE(align.has_value());
  double sq = 0;
  for (size_t k = 0; k < estimated.size(); ++k) {
    sq += ((*align * estimated[k]) - truth[k]).squaredNorm();
  }
  const double ate = std::sqrt(sq / estimated.size());
  std::printf(
      "kitti: %zu of %d keyframes kept, %zu points, %zu observations, "
      "reprojection median/p95 %.2f/%.2f sigma, keyframe ATE %.3f m over "
      "%.0f m, scale %.3f, fewest inliers %d, %.1f ms per keyframe\n",
      map->NumKeyframes(), num_keyframes, map->NumPoints(), errors.size(),
      errors[errors.size() / 2], errors[errors.size() * 95 / 100], ate,
      (truth.back() - truth.front()).norm(), align->scale, min_inliers,
      mapping_ms / (num_keyframes - 2));
  EXPECT_GT(map->NumPoints(), 1000u);
  EXPECT_LT(errors[errors.size() / 2], 1.0);
  EXPECT_LT(errors[errors.size() * 95 / 100], 2.5);
  EXPECT_LT(ate, 0.5);
}

}  // namespace
}  // namespace slamdb
