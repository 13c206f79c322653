#include "export/colmap_check.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "util/check.h"

namespace slamdb {
namespace {

// A camera walking along a curve and looking around: world_from_cam of
// frame i (non-collinear centres, path length ~ 0.1 * i).
Rigid3d WorldFromCam(int i) {
  const double t = 0.1 * i;
  const Eigen::Vector3d center(t, 0.3 * std::sin(t), 0.05 * t * t);
  const Eigen::Quaterniond rotation(Eigen::AngleAxisd(0.2 * t, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(0.05 * t, Eigen::Vector3d::UnitX()));
  return Rigid3d(rotation, center);
}

FrameRow MakeFrame(frame_t id, FrameStatus status, map_t map_id = 0) {
  FrameRow f;
  f.frame_id = id;
  f.image_path = "images/" + std::to_string(id) + ".png";
  f.status = status;
  if (status == FrameStatus::kTracked || status == FrameStatus::kRecovered) {
    f.map_id = map_id;
    f.cam_from_world = WorldFromCam(static_cast<int>(id)).Inverse();
  } else {
    f.reason = FailureReason::kTrackingFailed;
  }
  return f;
}

// colmap_from_slamdb: scale 2.5, a rotation about a skew axis, an offset.
Sim3d ColmapFromSlamdb() {
  Sim3d s;
  s.scale = 2.5;
  s.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  s.translation = Eigen::Vector3d(4, -1, 7);
  return s;
}

// The COLMAP image of slamdb pose world_from_cam, in COLMAP's world.
ColmapImage ImageOf(const std::string& name, uint32_t image_id, const Rigid3d& world_from_cam,
                    const Sim3d& colmap_from_slamdb) {
  const Rigid3d colmap_world_from_cam(colmap_from_slamdb.rotation * world_from_cam.rotation,
                                      colmap_from_slamdb * world_from_cam.translation);
  const Rigid3d cam_from_world = colmap_world_from_cam.Inverse();
  ColmapImage image;
  image.image_id = image_id;
  image.name = name;
  const Eigen::Quaterniond& q = cam_from_world.rotation;
  image.qvec = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
  image.tvec = cam_from_world.translation;
  return image;
}

// Frames 0-4 recovered, 5-24 tracked, 25-27 lost, 28-29 tracked (map 0).
std::vector<FrameRow> MakeRun() {
  std::vector<FrameRow> frames;
  for (frame_t i = 0; i < 30; ++i) {
    const FrameStatus status = i < 5                ? FrameStatus::kRecovered
                               : i >= 25 && i < 28 ? FrameStatus::kLost
                                                   : FrameStatus::kTracked;
    frames.push_back(MakeFrame(i, status));
  }
  return frames;
}

// COLMAP registers frames 0-23 and the lost frame 26 at their true poses,
// plus an image slamdb does not have.
ColmapModel MakeModel(const Sim3d& colmap_from_slamdb) {
  ColmapModel model;
  for (int i = 0; i <= 26; ++i) {
    if (i >= 24 && i != 26) continue;
    model.images.push_back(ImageOf("images/" + std::to_string(i) + ".png", i + 1,
                                   WorldFromCam(i), colmap_from_slamdb));
  }
  model.images.push_back(ImageOf("elsewhere.png", 100, WorldFromCam(3), colmap_from_slamdb));
  return model;
}

TEST(ColmapCheckTest, KnownSimilarityAgreesEverywhere) {
  const std::vector<FrameRow> frames = MakeRun();
  const ColmapCheckResult r =
      CompareWithColmap(frames, {{"mapped/0", MakeModel(ColmapFromSlamdb())}}, {});
  ASSERT_EQ(r.models.size(), 1u);
  EXPECT_EQ(r.models[0].images, 26);
  EXPECT_EQ(r.models[0].unknown_images, 1);
  EXPECT_EQ(r.models[0].slamdb_unposed, 1);
  ASSERT_EQ(r.models[0].alignments.size(), 1u);
  const MapAlignment& a = r.models[0].alignments[0];
  EXPECT_EQ(a.common_frames, 24);
  EXPECT_EQ(a.inliers, 24);
  ASSERT_TRUE(a.slamdb_from_colmap.has_value());
  EXPECT_NEAR(a.slamdb_from_colmap->scale, 1 / 2.5, 1e-9);
  EXPECT_LT(RotationAngleDeg(a.slamdb_from_colmap->rotation, ColmapFromSlamdb().rotation.conjugate()),
            1e-6);

  EXPECT_EQ(r.slamdb.tracked, 22);
  EXPECT_EQ(r.slamdb.recovered, 5);
  EXPECT_EQ(r.slamdb.lost, 3);
  EXPECT_EQ(r.both.tracked, 19);
  EXPECT_EQ(r.both.recovered, 5);
  EXPECT_EQ(r.only_slamdb.tracked, 3);  // 24, 28, 29.
  EXPECT_EQ(r.only_slamdb.recovered, 0);
  EXPECT_EQ(r.only_colmap.lost, 1);  // 26.
  EXPECT_EQ(r.neither.lost, 2);
  EXPECT_EQ(r.colmap_registered, 25);
  EXPECT_EQ(r.unknown_images, 1);
  ASSERT_TRUE(r.rotation_deg.has_value());
  EXPECT_EQ(r.rotation_deg->count, 24);
  EXPECT_LT(r.rotation_deg->max, 1e-6);
  EXPECT_LT(r.position->max, 1e-9);
  EXPECT_LT(r.position_rel->max, 1e-9);
  EXPECT_EQ(r.agree, 24);
  EXPECT_EQ(r.disagree, 0);
  EXPECT_EQ(r.recovered_agree, 5);
  EXPECT_EQ(r.recovered_disagree + r.recovered_not_registered + r.recovered_not_aligned, 0);

  ASSERT_EQ(r.frames.size(), 30u);
  EXPECT_EQ(r.frames[2].verdict, ColmapVerdict::kAgrees);
  EXPECT_EQ(r.frames[2].model_index, 0);
  EXPECT_TRUE(r.frames[2].alignment_inlier);
  EXPECT_EQ(r.frames[24].verdict, ColmapVerdict::kNotRegistered);
  EXPECT_EQ(r.frames[24].model_index, -1);
  EXPECT_EQ(r.frames[26].verdict, ColmapVerdict::kNotPosed);
  EXPECT_EQ(r.frames[26].model_index, 0);
  EXPECT_EQ(r.frames[26].map_id, kInvalidMapId);
  EXPECT_FALSE(r.frames[26].rotation_deg.has_value());
}

TEST(ColmapCheckTest, SmallNoiseAgrees) {
  const std::vector<FrameRow> frames = MakeRun();
  ColmapModel model = MakeModel(ColmapFromSlamdb());
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 0.002);
  for (ColmapImage& image : model.images) {
    image.tvec += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  }
  const ColmapCheckResult r = CompareWithColmap(frames, {{"m", model}}, {});
  EXPECT_EQ(r.agree, 24);
  EXPECT_EQ(r.disagree, 0);
  EXPECT_GT(r.position->median, 0);
  EXPECT_LT(r.position_rel->max, 0.005);
}

// One recovered frame with a wrong rotation, one tracked frame with a wrong
// position: both flagged, the others agree (the robust fit leaves the wrong
// position out).
TEST(ColmapCheckTest, CorruptedPosesDisagree) {
  const std::vector<FrameRow> frames = MakeRun();
  const Sim3d colmap_from_slamdb = ColmapFromSlamdb();
  ColmapModel model = MakeModel(colmap_from_slamdb);
  Rigid3d turned = WorldFromCam(2);
  turned.rotation = turned.rotation * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ());  // 11.5 deg.
  model.images[2] = ImageOf("images/2.png", 3, turned, colmap_from_slamdb);
  Rigid3d moved = WorldFromCam(10);
  moved.translation += Eigen::Vector3d(0, 0.4, 0);  // ~14 % of the path.
  model.images[10] = ImageOf("images/10.png", 11, moved, colmap_from_slamdb);

  const ColmapCheckResult r = CompareWithColmap(frames, {{"m", model}}, {});
  EXPECT_EQ(r.frames[2].verdict, ColmapVerdict::kDisagrees);
  EXPECT_NEAR(*r.frames[2].rotation_deg, 0.2 * 180 / M_PI, 1e-6);
  EXPECT_LT(*r.frames[2].position_rel, 1e-9);
  EXPECT_EQ(r.frames[10].verdict, ColmapVerdict::kDisagrees);
  EXPECT_FALSE(r.frames[10].alignment_inlier);
  EXPECT_NEAR(*r.frames[10].position, 0.4, 1e-9);
  EXPECT_FALSE(r.frames[2].alignment_inlier);
  EXPECT_EQ(r.models[0].alignments[0].inliers, 22);
  EXPECT_EQ(r.agree, 22);
  EXPECT_EQ(r.disagree, 2);
  EXPECT_EQ(r.recovered_agree, 4);
  EXPECT_EQ(r.recovered_disagree, 1);
  for (const FrameComparison& c : r.frames) {
    if (c.frame_id == 2 || c.frame_id == 10 || !c.rotation_deg) continue;
    EXPECT_LT(*c.rotation_deg, 1e-6) << c.frame_id;
    EXPECT_LT(*c.position, 1e-9) << c.frame_id;
  }
  EXPECT_NEAR(r.rotation_deg->max, 0.2 * 180 / M_PI, 1e-6);

  // Thresholds are options: a looser rotation bound accepts frame 2.
  ColmapCheckOptions loose;
  loose.max_rotation_deg = 15;
  EXPECT_EQ(CompareWithColmap(frames, {{"m", model}}, loose).frames[2].verdict,
            ColmapVerdict::kAgrees);
}

// A straight drive: the centres are collinear, the orientations fix the
// alignment's rotation about the line.
TEST(ColmapCheckTest, CollinearCentresAreAlignedByTheOrientations) {
  std::vector<FrameRow> frames;
  ColmapModel model;
  const Sim3d colmap_from_slamdb = ColmapFromSlamdb();
  for (int i = 0; i < 20; ++i) {
    const Rigid3d world_from_cam(
        Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * i, Eigen::Vector3d::UnitY())),
        Eigen::Vector3d(0, 0, 0.5 * i));
    FrameRow f = MakeFrame(i, FrameStatus::kTracked);
    f.cam_from_world = world_from_cam.Inverse();
    frames.push_back(f);
    Rigid3d colmap_pose = world_from_cam;
    if (i == 7) {
      colmap_pose.rotation = colmap_pose.rotation * Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ());
    }
    model.images.push_back(ImageOf(f.image_path, i + 1, colmap_pose, colmap_from_slamdb));
  }
  const ColmapCheckResult r = CompareWithColmap(frames, {{"m", model}}, {});
  ASSERT_TRUE(r.models[0].alignments[0].slamdb_from_colmap.has_value());
  EXPECT_EQ(r.models[0].alignments[0].inliers, 19);
  EXPECT_EQ(r.disagree, 1);
  EXPECT_EQ(r.frames[7].verdict, ColmapVerdict::kDisagrees);
  EXPECT_NEAR(*r.frames[7].rotation_deg, 0.1 * 180 / M_PI, 1e-6);
  for (const FrameComparison& c : r.frames) {
    if (c.frame_id == 7) continue;
    EXPECT_LT(*c.rotation_deg, 1e-6) << c.frame_id;
    EXPECT_LT(*c.position, 1e-9) << c.frame_id;
  }
}

// Every frame of a model at one place: no scale, not aligned.
TEST(ColmapCheckTest, CoincidentCentresAreNotAligned) {
  const std::vector<FrameRow> frames = MakeRun();
  ColmapModel model;
  for (int i = 0; i < 10; ++i) {
    Rigid3d w = WorldFromCam(i);
    w.translation = Eigen::Vector3d(1, 2, 3);
    model.images.push_back(ImageOf(frames[i].image_path, i + 1, w, ColmapFromSlamdb()));
  }
  const ColmapCheckResult r = CompareWithColmap(frames, {{"m", model}}, {});
  EXPECT_FALSE(r.models[0].alignments[0].slamdb_from_colmap.has_value());
  EXPECT_EQ(r.frames[6].verdict, ColmapVerdict::kNotAligned);
}

// Each slamdb map has its own scale and origin: aligned separately.
TEST(ColmapCheckTest, MapsAreAlignedSeparately) {
  std::vector<FrameRow> frames = MakeRun();
  const Sim3d colmap_from_slamdb = ColmapFromSlamdb();
  ColmapModel model = MakeModel(colmap_from_slamdb);
  // Frames 12-23 are map 1, in a world scaled by 0.1 and shifted.
  Sim3d map1_from_map0;
  map1_from_map0.scale = 0.1;
  map1_from_map0.translation = Eigen::Vector3d(5, 5, 5);
  for (FrameRow& f : frames) {
    if (f.frame_id < 12 || f.frame_id > 23) continue;
    f.map_id = 1;
    const Rigid3d w = WorldFromCam(static_cast<int>(f.frame_id));
    f.cam_from_world = Rigid3d(w.rotation, map1_from_map0 * w.translation).Inverse();
  }
  const ColmapCheckResult r = CompareWithColmap(frames, {{"m", model}}, {});
  ASSERT_EQ(r.models[0].alignments.size(), 2u);
  EXPECT_EQ(r.models[0].alignments[0].map_id, 0);
  EXPECT_EQ(r.models[0].alignments[0].common_frames, 12);
  EXPECT_EQ(r.models[0].alignments[1].map_id, 1);
  EXPECT_EQ(r.models[0].alignments[1].common_frames, 12);
  EXPECT_NEAR(r.models[0].alignments[1].slamdb_from_colmap->scale, 0.1 / 2.5, 1e-9);
  EXPECT_EQ(r.agree, 24);
  EXPECT_LT(r.position_rel->max, 1e-9);
  // The position errors are in each map's units: map 1's are 10x smaller,
  // but so is its trajectory.
  EXPECT_GT(r.models[0].alignments[0].trajectory_length,
            5 * r.models[0].alignments[1].trajectory_length);
}

TEST(ColmapCheckTest, TooFewCommonFramesAreNotAligned) {
  const std::vector<FrameRow> frames = MakeRun();
  ColmapModel model = MakeModel(ColmapFromSlamdb());
  model.images.resize(4);  // Frames 0-3.
  const ColmapCheckResult r = CompareWithColmap(frames, {{"m", model}}, {});
  ASSERT_EQ(r.models[0].alignments.size(), 1u);
  EXPECT_FALSE(r.models[0].alignments[0].slamdb_from_colmap.has_value());
  EXPECT_EQ(r.models[0].alignments[0].inliers, 0);
  EXPECT_EQ(r.frames[1].verdict, ColmapVerdict::kNotAligned);
  EXPECT_EQ(r.recovered_not_aligned, 4);
  EXPECT_EQ(r.recovered_not_registered, 1);
  EXPECT_EQ(r.both.total(), 4);
  EXPECT_FALSE(r.rotation_deg.has_value());

  ColmapCheckOptions options;
  options.min_common_frames = 3;
  EXPECT_EQ(CompareWithColmap(frames, {{"m", model}}, options).recovered_agree, 4);
}

// A frame in two models is judged in the aligned one sharing most frames.
TEST(ColmapCheckTest, FrameInTwoModelsUsesTheLargerAlignment) {
  const std::vector<FrameRow> frames = MakeRun();
  const ColmapModel big = MakeModel(ColmapFromSlamdb());
  ColmapModel small;
  Sim3d other;
  other.scale = 0.5;
  for (int i = 0; i < 6; ++i) {
    Rigid3d w = WorldFromCam(i);
    if (i == 4) w.rotation = w.rotation * Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX());
    small.images.push_back(ImageOf("images/" + std::to_string(i) + ".png", i + 1, w, other));
  }
  const ColmapCheckResult r = CompareWithColmap(frames, {{"small", small}, {"big", big}}, {});
  EXPECT_EQ(r.frames[4].model_index, 1);
  EXPECT_EQ(r.frames[4].verdict, ColmapVerdict::kAgrees);
  EXPECT_EQ(r.colmap_registered, 25);
  EXPECT_EQ(r.both.total(), 24);
  EXPECT_EQ(r.models[0].alignments[0].common_frames, 6);
}

// Frames 0..n-1, all tracked in map 0, whose slamdb trajectory moves
// `shrink` times less than the true one from frame `from` on (scale drift:
// each stretch is consistent on its own); and COLMAP's model of the true
// trajectory under ColmapFromSlamdb().
struct DriftingRun {
  std::vector<FrameRow> frames;
  ColmapModel model;
};
DriftingRun MakeDriftingRun(int n, int from, double shrink) {
  DriftingRun run;
  const Eigen::Vector3d anchor = WorldFromCam(from).translation;
  for (int i = 0; i < n; ++i) {
    FrameRow f = MakeFrame(i, FrameStatus::kTracked);
    Rigid3d world_from_cam = WorldFromCam(i);
    if (i >= from) world_from_cam.translation = anchor + (world_from_cam.translation - anchor) / shrink;
    f.cam_from_world = world_from_cam.Inverse();
    run.frames.push_back(f);
    run.model.images.push_back(ImageOf(f.image_path, i + 1, WorldFromCam(i), ColmapFromSlamdb()));
  }
  return run;
}

TEST(ColmapCheckTest, ConsistentScaleAgreesInEveryWindow) {
  const DriftingRun run = MakeDriftingRun(200, 200, 1);
  const ColmapCheckResult r = CompareWithColmap(run.frames, {{"mapped/0", run.model}}, {});
  const MapAlignment& a = r.models.at(0).alignments.at(0);
  ASSERT_EQ(a.windows.size(), 4u);
  EXPECT_EQ(a.windows[1].first_frame, 50);
  EXPECT_EQ(a.windows[1].last_frame, 99);
  EXPECT_EQ(a.windows[1].frames, 50);
  for (const ColmapWindowScale& w : a.windows) {
    EXPECT_NEAR(*w.scale, 1 / 2.5, 1e-9);  // slamdb per COLMAP unit.
    EXPECT_NEAR(*w.relative_scale, 1, 1e-9);
  }
  ASSERT_TRUE(r.scale_ratio.has_value());
  EXPECT_NEAR(*r.scale_ratio, 1, 1e-9);
  EXPECT_EQ(r.agree, 200);
  EXPECT_EQ(r.verdict, ColmapCheckVerdict::kAgrees);
}

TEST(ColmapCheckTest, ScaleDriftIsSeenWhereEveryFrameAgrees) {
  // slamdb moves 3x less from frame 100 on; with a loose position bound
  // every frame agrees, the window scales do not.
  const DriftingRun run = MakeDriftingRun(200, 100, 3);
  ColmapCheckOptions options;
  options.max_position_rel = 1;
  const ColmapCheckResult r = CompareWithColmap(run.frames, {{"mapped/0", run.model}}, options);
  EXPECT_EQ(r.agree, 200);
  EXPECT_EQ(r.disagree, 0);
  const MapAlignment& a = r.models.at(0).alignments.at(0);
  ASSERT_EQ(a.windows.size(), 4u);
  // Each window is one exact similarity: 2.5 before frame 100, 7.5 after
  // (COLMAP per slamdb unit); the relative scale is above 1 where slamdb
  // moves less.
  EXPECT_NEAR(*a.windows[0].scale, 1 / 2.5, 1e-9);
  EXPECT_NEAR(*a.windows[3].scale, 1 / 7.5, 1e-9);
  EXPECT_NEAR(*a.windows[2].relative_scale / *a.windows[1].relative_scale, 3, 1e-9);
  EXPECT_NEAR(*a.windows[0].relative_scale, a.slamdb_from_colmap->scale * 2.5, 1e-9);
  EXPECT_NEAR(*a.scale_ratio, 3, 1e-9);
  EXPECT_NEAR(*r.scale_ratio, 3, 1e-9);
  EXPECT_EQ(r.verdict, ColmapCheckVerdict::kDisagrees);
  // A bound above the drift lets it agree.
  options.max_scale_ratio = 3.5;
  EXPECT_EQ(CompareWithColmap(run.frames, {{"mapped/0", run.model}}, options).verdict,
            ColmapCheckVerdict::kAgrees);
}

TEST(ColmapCheckTest, WindowsTakeAShortRemainderAndNeedTwo) {
  // 120 common frames in windows of 50: 0-49 and 50-119 (20 < 25 joins).
  DriftingRun run = MakeDriftingRun(120, 120, 1);
  ColmapCheckResult r = CompareWithColmap(run.frames, {{"mapped/0", run.model}}, {});
  const MapAlignment& a = r.models.at(0).alignments.at(0);
  ASSERT_EQ(a.windows.size(), 2u);
  EXPECT_EQ(a.windows[1].first_frame, 50);
  EXPECT_EQ(a.windows[1].last_frame, 119);
  EXPECT_EQ(a.windows[1].frames, 70);
  EXPECT_EQ(r.verdict, ColmapCheckVerdict::kAgrees);
  // 30 frames: one window, no ratio; every frame agrees, yet no verdict.
  r = CompareWithColmap(MakeRun(), {{"mapped/0", MakeModel(ColmapFromSlamdb())}}, {});
  EXPECT_EQ(r.models.at(0).alignments.at(0).windows.size(), 1u);
  EXPECT_FALSE(r.scale_ratio.has_value());
  EXPECT_EQ(r.agree, 24);
  EXPECT_EQ(r.verdict, ColmapCheckVerdict::kInconclusive);
  // A frame that disagrees decides without a ratio.
  std::vector<FrameRow> frames = MakeRun();
  Rigid3d moved = frames[10].cam_from_world->Inverse();
  moved.translation += Eigen::Vector3d(0, 1, 0);
  frames[10].cam_from_world = moved.Inverse();
  r = CompareWithColmap(frames, {{"mapped/0", MakeModel(ColmapFromSlamdb())}}, {});
  EXPECT_EQ(r.disagree, 1);
  EXPECT_EQ(r.verdict, ColmapCheckVerdict::kDisagrees);
  EXPECT_EQ(CompareWithColmap(MakeRun(), {}, {}).verdict, ColmapCheckVerdict::kInconclusive);
}

TEST(ColmapCheckTest, NoModels) {
  const ColmapCheckResult r = CompareWithColmap(MakeRun(), {}, {});
  EXPECT_EQ(r.only_slamdb.total(), 27);
  EXPECT_EQ(r.recovered_not_registered, 5);
  EXPECT_EQ(r.colmap_registered, 0);
  EXPECT_FALSE(r.position.has_value());
}

TEST(ColmapCheckTest, PreconditionsAreChecked) {
  std::vector<FrameRow> frames = MakeRun();
  frames[3].image_path = frames[4].image_path;
  EXPECT_THROW(CompareWithColmap(frames, {}, {}), CheckError);
  ColmapCheckOptions options;
  options.min_common_frames = 2;
  EXPECT_FALSE(options.Check());
  EXPECT_THROW(CompareWithColmap(MakeRun(), {}, options), CheckError);
  options = ColmapCheckOptions();
  options.window_frames = 2;
  EXPECT_FALSE(options.Check());
  options = ColmapCheckOptions();
  options.max_scale_ratio = 0.9;
  EXPECT_FALSE(options.Check());
}

TEST(ColmapCheckTest, Helpers) {
  EXPECT_EQ(FormatIdRanges({9, 3, 4, 5, 12, 13, 40, 4}), "3-5, 9, 12-13, 40");
  EXPECT_EQ(FormatIdRanges({}), "");
  const std::optional<DisagreementStats> s = ComputeDisagreementStats({4, 1, 3, 2});
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->count, 4);
  EXPECT_DOUBLE_EQ(s->median, 2.5);
  EXPECT_DOUBLE_EQ(s->mean, 2.5);
  EXPECT_DOUBLE_EQ(s->max, 4);
  EXPECT_DOUBLE_EQ(ComputeDisagreementStats({5, 1, 3})->median, 3);
  EXPECT_FALSE(ComputeDisagreementStats({}).has_value());
  EXPECT_STREQ(ToString(ColmapVerdict::kNotRegistered), "not_registered");
  EXPECT_STREQ(ToString(ColmapCheckVerdict::kInconclusive), "inconclusive");
}

}  // namespace
}  // namespace slamdb
