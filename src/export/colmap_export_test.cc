#include "export/colmap_export.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "db/colmap_database.h"
#include "util/check.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using Coordinates = ColmapExportOptions::Coordinates;

class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    path_ =
        (fs::temp_directory_path() / ("slamdb_colmap_export_test_" + std::to_string(::getpid()) +
                                      "_" + std::to_string(counter++)))
            .string();
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

Camera DistortedCamera() {
  Camera c;
  c.width = 640;
  c.height = 480;
  c.fx = 500;
  c.fy = 505;
  c.cx = 319.5;
  c.cy = 239.5;
  c.k1 = -0.2;
  c.k2 = 0.05;
  c.p1 = 0.001;
  c.p2 = -0.0005;
  return c;
}

// A synthetic run in an in-memory slamdb database: map 0 is frames 0-3
// (keyframes 0, 2, 3 observe points 0-39; point 38 only by frame 0, point 39
// culled), frame 4 is lost (matched to frame 3), map 1 is frames 5 and 6
// observing points 100-109. Keypoints are the exact projections (in reverse
// point order on odd frames, plus 3 unmatched ones), so every reprojection
// error is float rounding only.
class ColmapExportTest : public ::testing::Test {
 protected:
  ColmapExportTest() : db_(":memory:", Database::Mode::kCreate) {
    camera_ = DistortedCamera();
    RunInfo run;
    run.program_version = "test";
    run.config_yaml = "";
    db_.WriteRun(run);
    db_.WriteCamera(camera_);
    db_.WriteMap({0, 0, MapReason::kInit});
    db_.WriteMap({1, 5, MapReason::kReinit});
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> x(-2, 2), y(-1.5, 1.5), z(5, 8);
    for (int j = 0; j < 40; ++j) points_[j] = {x(rng), y(rng), z(rng)};
    for (int j = 100; j < 110; ++j) points_[j] = {x(rng), y(rng), z(rng)};
    for (frame_t f = 0; f < 7; ++f) WriteSyntheticFrame(f);
    for (const auto& [id, position] : points_) {
      MapPointRecord p;
      p.point_id = id;
      p.map_id = id < 100 ? 0 : 1;
      p.position = position;
      p.created_frame_id = id < 100 ? 0 : 5;
      db_.WriteMapPoint(p);
    }
    std::vector<Observation> observations;
    for (const auto& [id, position] : points_) {
      const std::vector<frame_t> observers =
          id >= 100 ? std::vector<frame_t>{5, 6}
                    : (id == 38 ? std::vector<frame_t>{0} : std::vector<frame_t>{0, 2, 3});
      for (frame_t f : observers) observations.push_back({id, f, KeypointOf(f, id)});
    }
    db_.WriteObservations(observations);
    db_.MarkPointCulled(39);
  }

  static Rigid3d PoseOf(frame_t f) {
    const double s = static_cast<double>(f % 5);
    const Eigen::Quaterniond r(Eigen::AngleAxisd(0.03 * s, Eigen::Vector3d::UnitY()));
    const Eigen::Vector3d center(0.25 * s, 0.02 * s, 0);
    return Rigid3d(r, -(r * center));
  }

  // The keypoint index of point `id` in frame f.
  int KeypointOf(frame_t f, point3d_t id) const {
    const std::vector<point3d_t> ids = PointsSeenBy(f);
    const int i = static_cast<int>(std::find(ids.begin(), ids.end(), id) - ids.begin());
    return f % 2 == 1 ? static_cast<int>(ids.size()) - 1 - i : i;
  }

  std::vector<point3d_t> PointsSeenBy(frame_t f) const {
    std::vector<point3d_t> ids;
    for (const auto& [id, position] : points_) {
      if ((f < 5) == (id < 100)) ids.push_back(id);
    }
    return ids;
  }

  void WriteSyntheticFrame(frame_t f) {
    FrameRecord r;
    r.frame_id = f;
    r.timestamp = 0.1 * static_cast<double>(f);
    r.image_path = "images/" + std::to_string(f) + ".png";
    if (f == 4) {
      r.status = FrameStatus::kLost;
      r.reason = FailureReason::kTooFewMatches;
    } else {
      r.status = f == 1 ? FrameStatus::kRecovered : FrameStatus::kTracked;
      r.reason = FailureReason::kNone;
      r.map_id = f < 5 ? 0 : 1;
      r.cam_from_world = PoseOf(f);
      r.is_keyframe = f != 1;
    }
    const std::vector<point3d_t> ids = PointsSeenBy(f);
    r.keypoints.resize(ids.size() + 3);
    for (point3d_t id : ids) {
      const Eigen::Vector3d pc = PoseOf(f) * points_.at(id);
      const Eigen::Vector2d n = pc.head<2>() / pc.z();
      Keypoint& k = r.keypoints[KeypointOf(f, id)];
      const Eigen::Vector2d raw = camera_.NormalizedToImage(n);
      const Eigen::Vector2d undistorted = camera_.NormalizedToUndistorted(n);
      k.raw_u = static_cast<float>(raw.x());
      k.raw_v = static_cast<float>(raw.y());
      k.u = static_cast<float>(undistorted.x());
      k.v = static_cast<float>(undistorted.y());
      k.angle_deg = static_cast<float>(id % 360);
      k.octave = static_cast<int>(id % 3);
    }
    for (size_t i = ids.size(); i < r.keypoints.size(); ++i) {
      r.keypoints[i].raw_u = r.keypoints[i].u = 10.0f * static_cast<float>(i);
      r.keypoints[i].raw_v = r.keypoints[i].v = 7.0f;
    }
    r.descriptors.assign(r.keypoints.size() * kDescriptorBytes, static_cast<uint8_t>(f));
    auto add_matches = [&](frame_t other, int num_points, const char* kind) {
      FrameMatches m;
      m.other_frame_id = other;
      m.kind = kind;
      for (int j = 0; j < num_points; ++j)
        m.pairs.emplace_back(KeypointOf(f, j), KeypointOf(other, j));
      r.frame_matches.push_back(m);
      return &r.frame_matches.back();
    };
    if (f == 1) add_matches(0, 40, "keyframe");
    if (f == 4) add_matches(3, 20, "keyframe");
    if (f == 2) {
      // Repeats what the observations imply, then one conflicting pair.
      add_matches(0, 10, "keyframe")->pairs.emplace_back(KeypointOf(2, 0), KeypointOf(0, 5));
    }
    db_.WriteFrame(r);
  }

  Database db_;
  Camera camera_;
  std::map<point3d_t, Eigen::Vector3d> points_;
};

TEST(ColmapConversionTest, CameraModelsAndPixelConvention) {
  Camera pinhole = DistortedCamera();
  pinhole.k1 = pinhole.k2 = pinhole.p1 = pinhole.p2 = 0;
  const ColmapCamera a = ToColmapCamera(pinhole, 1, Coordinates::kDetected);
  EXPECT_EQ(a.model_id, kColmapPinhole);
  EXPECT_THAT(a.params, ElementsAre(500, 505, 320, 240));
  const ColmapCamera b = ToColmapCamera(DistortedCamera(), 2, Coordinates::kDetected);
  EXPECT_EQ(b.camera_id, 2u);
  EXPECT_EQ(b.model_id, kColmapOpenCv);
  EXPECT_THAT(b.params, ElementsAre(500, 505, 320, 240, -0.2, 0.05, 0.001, -0.0005));
  Camera k3 = DistortedCamera();
  k3.k3 = 0.01;
  const ColmapCamera c = ToColmapCamera(k3, 1, Coordinates::kDetected);
  EXPECT_EQ(c.model_id, kColmapFullOpenCv);
  EXPECT_THAT(c.params, ElementsAre(500, 505, 320, 240, -0.2, 0.05, 0.001, -0.0005, 0.01, 0, 0, 0));
  EXPECT_EQ(ToColmapCamera(k3, 1, Coordinates::kUndistorted).model_id, kColmapPinhole);

  Keypoint k;
  k.raw_u = 10.25f;
  k.raw_v = 0.0f;
  k.u = 11.75f;
  k.v = -3.5f;
  k.angle_deg = 90;
  k.octave = 2;
  EXPECT_EQ(ToColmapPixel(k, Coordinates::kDetected), Eigen::Vector2d(10.75, 0.5));
  EXPECT_EQ(ToColmapPixel(k, Coordinates::kUndistorted), Eigen::Vector2d(12.25, -3.0));
  ColmapExportOptions options;
  const ColmapKeypoint ck = ToColmapKeypoint(k, options);
  EXPECT_EQ(ck.x, 10.75f);
  EXPECT_NEAR(ck.a11, 0, 1e-6);
  EXPECT_NEAR(ck.a21, 1.44, 1e-6);  // scale 1.2^2, x axis turned to +y (down).
  EXPECT_NEAR(ck.a12, -1.44, 1e-6);
  EXPECT_NEAR(ck.a22, 0, 1e-6);
}

TEST(ColmapConversionTest, PairMatchesAreOneToOneFromTheSmallerId) {
  ColmapPairMatches pairs;
  EXPECT_TRUE(pairs.Add(5, 10, 2, 20));   // Stored as (2, 5): (20, 10).
  EXPECT_FALSE(pairs.Add(2, 20, 5, 10));  // The same correspondence again.
  EXPECT_FALSE(pairs.Add(5, 10, 2, 21));  // Keypoint 10 of image 5 is taken.
  EXPECT_FALSE(pairs.Add(2, 20, 5, 11));  // Keypoint 20 of image 2 is taken.
  EXPECT_TRUE(pairs.Add(2, 21, 5, 11));
  EXPECT_TRUE(pairs.Add(2, 20, 3, 10));  // Another pair.
  EXPECT_EQ(pairs.num_conflicts(), 2);
  ASSERT_EQ(pairs.pairs().size(), 2u);
  EXPECT_THAT(pairs.pairs().at({2, 5}), ElementsAre(ColmapMatch(20, 10), ColmapMatch(21, 11)));
  EXPECT_THROW(pairs.Add(3, 1, 3, 2), CheckError);
}

TEST_F(ColmapExportTest, DatabaseHoldsEveryFrameAndMatch) {
  TempDir dir;
  const ColmapExportSummary summary = ExportColmap(db_, dir.path(), {});
  EXPECT_EQ(summary.images, 7);
  EXPECT_EQ(summary.cameras, 1);
  EXPECT_EQ(summary.conflicting_matches, 1);
  const ColmapDatabase colmap(dir.path() + "/database.db", ColmapDatabase::Mode::kReadOnly);
  const std::vector<ColmapCameraRow> cameras = colmap.ReadCameras();
  ASSERT_EQ(cameras.size(), 1u);
  EXPECT_EQ(cameras[0].model_id, kColmapOpenCv);
  EXPECT_THAT(cameras[0].params, ElementsAre(500, 505, 320, 240, -0.2, 0.05, 0.001, -0.0005));
  const std::vector<ColmapImageRow> images = colmap.ReadImages();
  ASSERT_EQ(images.size(), 7u);
  for (frame_t f = 0; f < 7; ++f) {
    EXPECT_EQ(images[f].image_id, f + 1);
    EXPECT_EQ(images[f].name, "images/" + std::to_string(f) + ".png");
    const FrameRecord record = *db_.ReadFrameRecord(f);
    const std::vector<ColmapKeypoint> keypoints = colmap.ReadKeypoints(images[f].image_id);
    ASSERT_EQ(keypoints.size(), record.keypoints.size());
    for (size_t i = 0; i < keypoints.size(); ++i) {
      EXPECT_EQ(keypoints[i].x, static_cast<float>(double{record.keypoints[i].raw_u} + 0.5));
      EXPECT_EQ(keypoints[i].y, static_cast<float>(double{record.keypoints[i].raw_v} + 0.5));
    }
  }

  // Pairs: 0-1 and 0-2 (frame matches, observations), 0-3 and 2-3
  // (observations), 3-4 (lost frame 4's matches), 5-6 (map 1).
  std::map<std::pair<uint32_t, uint32_t>, ColmapTwoViewGeometry> geometries;
  for (auto& [pair_id, g] : colmap.ReadTwoViewGeometries()) {
    geometries[ColmapImagePair(pair_id)] = g;
  }
  std::vector<std::pair<uint32_t, uint32_t>> ids;
  for (const auto& [pair, g] : geometries) ids.push_back(pair);
  EXPECT_THAT(ids,
              ElementsAre(std::make_pair(1u, 2u), std::make_pair(1u, 3u), std::make_pair(1u, 4u),
                          std::make_pair(3u, 4u), std::make_pair(4u, 5u), std::make_pair(6u, 7u)));
  const ColmapTwoViewGeometry& lost_pair = geometries[std::make_pair(4u, 5u)];
  EXPECT_EQ(geometries[std::make_pair(1u, 2u)].inlier_matches.size(), 40u);
  EXPECT_EQ(geometries[std::make_pair(1u, 3u)].inlier_matches.size(), 38u);  // Points 0-37.
  EXPECT_EQ(lost_pair.inlier_matches.size(), 20u);
  EXPECT_EQ(lost_pair.config, ColmapTwoViewConfig::kUncalibrated);
  EXPECT_TRUE(lost_pair.qvec.isZero(0));
  EXPECT_EQ(colmap.ReadMatches().size(), geometries.size());

  // Calibrated pairs satisfy the epipolar constraint on their matches, in
  // undistorted normalized coordinates, and are one-to-one.
  for (const auto& [pair, g] : geometries) {
    if (pair.first == 4) continue;
    EXPECT_EQ(g.config, ColmapTwoViewConfig::kCalibrated);
    EXPECT_NEAR(g.tvec.norm(), 1, 1e-12);
    const FrameRecord r1 = *db_.ReadFrameRecord(pair.first - 1);
    const FrameRecord r2 = *db_.ReadFrameRecord(pair.second - 1);
    std::set<uint32_t> used1, used2;
    for (const auto& [i1, i2] : g.inlier_matches) {
      EXPECT_TRUE(used1.insert(i1).second);
      EXPECT_TRUE(used2.insert(i2).second);
      const Keypoint& k1 = r1.keypoints[i1];
      const Keypoint& k2 = r2.keypoints[i2];
      const Eigen::Vector2d n1 = camera_.UndistortedToNormalized({k1.u, k1.v});
      const Eigen::Vector2d n2 = camera_.UndistortedToNormalized({k2.u, k2.v});
      EXPECT_NEAR(n2.homogeneous().dot(g.E * n1.homogeneous()), 0, 1e-5);
      // F acts on COLMAP pixels of the undistorted coordinates.
      const Eigen::Vector3d p1(k1.u + 0.5, k1.v + 0.5, 1), p2(k2.u + 0.5, k2.v + 0.5, 1);
      EXPECT_NEAR(p2.dot(g.F * p1), 0, 1e-5);
    }
  }
}

TEST_F(ColmapExportTest, ModelPerMapWithPosesTracksAndErrors) {
  TempDir dir;
  const ColmapExportSummary summary = ExportColmap(db_, dir.path(), {});
  ASSERT_EQ(summary.models.size(), 2u);
  EXPECT_EQ(summary.models[0].dir, "sparse/0");
  EXPECT_EQ(summary.models[0].map_id, 0);
  EXPECT_EQ(summary.models[0].images, 4);
  EXPECT_EQ(summary.models[0].points, 38);
  EXPECT_EQ(summary.models[0].observations, 38 * 3);
  EXPECT_EQ(summary.models[0].short_tracks, 1);  // Point 38.
  EXPECT_LT(summary.models[0].mean_error_px, 1e-3);
  EXPECT_EQ(summary.models[1].dir, "sparse/1");
  EXPECT_EQ(summary.models[1].points, 10);

  const ColmapModel model = ReadColmapModelBinary(dir.path() + "/sparse/0");
  EXPECT_EQ(model.Validate(), "");
  ASSERT_EQ(model.images.size(), 4u);
  for (const ColmapImage& image : model.images) {
    const FrameRow row = *db_.ReadFrameRow(image.image_id - 1);
    const Eigen::Quaterniond& q = row.cam_from_world->rotation;
    EXPECT_LT((image.qvec - Eigen::Vector4d(q.w(), q.x(), q.y(), q.z())).norm(), 1e-15);
    EXPECT_EQ(image.tvec, row.cam_from_world->translation);
    EXPECT_EQ(image.name, row.image_path);
  }
  // Keyframe 0 links point j's keypoint to point3D j + 1; frame 1 (not a
  // keyframe) observes nothing.
  EXPECT_EQ(model.images[0].points2d[KeypointOf(0, 7)].point3d_id, 8u);
  EXPECT_EQ(model.images[0].points2d[KeypointOf(0, 38)].point3d_id, kColmapInvalidPoint3dId);
  for (const ColmapPoint2D& p : model.images[1].points2d) {
    EXPECT_EQ(p.point3d_id, kColmapInvalidPoint3dId);
  }
  for (const ColmapPoint3D& p : model.points3d) {
    EXPECT_EQ(p.xyz, points_.at(static_cast<point3d_t>(p.point3d_id) - 1));
    EXPECT_EQ(p.track.size(), 3u);
    EXPECT_LT(p.error, 1e-3);
    EXPECT_EQ(p.rgb, (std::array<uint8_t, 3>{128, 128, 128}));
  }
  // The text files hold the same model.
  const ColmapModel text = ReadColmapModelText(dir.path() + "/sparse/0");
  ASSERT_EQ(text.points3d.size(), model.points3d.size());
  EXPECT_EQ(text.images[2].qvec, model.images[2].qvec);
  EXPECT_EQ(text.points3d[5].xyz, model.points3d[5].xyz);
  EXPECT_EQ(text.images[3].points2d[4].xy, model.images[3].points2d[4].xy);
}

TEST_F(ColmapExportTest, UndistortedCoordinatesUsePinhole) {
  TempDir dir;
  ColmapExportOptions options;
  options.coordinates = Coordinates::kUndistorted;
  const ColmapExportSummary summary = ExportColmap(db_, dir.path(), options);
  EXPECT_LT(summary.models[0].mean_error_px, 1e-3);
  const ColmapModel model = ReadColmapModelBinary(dir.path() + "/sparse/0");
  EXPECT_EQ(model.cameras[0].model_id, kColmapPinhole);
  const FrameRecord r = *db_.ReadFrameRecord(2);
  EXPECT_EQ(model.images[2].points2d[3].xy,
            Eigen::Vector2d(double{r.keypoints[3].u} + 0.5, double{r.keypoints[3].v} + 0.5));
}

TEST_F(ColmapExportTest, OneMapGoesToSparse0) {
  TempDir dir;
  ColmapExportOptions options;
  options.map_id = 1;
  const ColmapExportSummary summary = ExportColmap(db_, dir.path(), options);
  ASSERT_EQ(summary.models.size(), 1u);
  EXPECT_EQ(summary.models[0].map_id, 1);
  EXPECT_FALSE(fs::exists(dir.path() + "/sparse/1"));
  const ColmapModel model = ReadColmapModelText(dir.path() + "/sparse/0");
  ASSERT_EQ(model.images.size(), 2u);
  EXPECT_EQ(model.images[0].image_id, 6u);
  EXPECT_EQ(summary.images, 7);  // The database has every frame anyway.

  TempDir other;
  options.map_id = 7;
  try {
    ExportColmap(db_, other.path(), options);
    ADD_FAILURE() << "an unknown map was exported";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(":memory:: no map 7 (its maps: 0, 1)"));
  }
}

TEST_F(ColmapExportTest, RefusesWhatColmapCannotHold) {
  FrameRecord twin = *db_.ReadFrameRecord(4);
  twin.frame_id = 7;
  twin.image_path = "images/3.png";
  db_.WriteFrame(twin);
  TempDir dir;
  try {
    ExportColmap(db_, dir.path(), {});
    ADD_FAILURE() << "two frames with one image were exported";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("frame 7 has the image_path of frame 3 ('images/3.png')"));
  }
}

}  // namespace
}  // namespace slamdb
