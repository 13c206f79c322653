#include "mapping/local_mapper.h"

#include <atomic>
#include <set>
#include <thread>

#include <gtest/gtest.h>

#include "mapping/mapping_test_util.h"
#include "util/check.h"

namespace slamdb {
namespace {

class LocalMapperTest : public ::testing::Test {
 protected:
  void SetUp() override {
    world_ = test::MakeWorld();
    for (int i = 0; i < 12; ++i) AddSyntheticKeyframe(i, test::PathPose(i));
  }

  const test::SyntheticKeyframe& AddSyntheticKeyframe(frame_t id,
                                                      const Rigid3d& pose) {
    kfs_[id] = test::MakeKeyframe(world_, id, pose);
    truth_.Add(kfs_[id]);
    return kfs_[id];
  }

  // An initial map of the given keyframes with every second of their
  // common world points (at the true positions).
  InitialMapProposal InitialProposal(const std::vector<frame_t>& keyframes,
                                     IdSource* ids) {
    std::vector<const test::SyntheticKeyframe*> ptrs;
    for (frame_t f : keyframes) ptrs.push_back(&kfs_.at(f));
    const std::vector<int> common = test::CommonLabels(ptrs);
    std::vector<int> planted;
    for (size_t k = 0; k < common.size(); k += 2) planted.push_back(common[k]);
    InitialMapProposal p;
    p.map = test::MakeMapWithPoints(ids->NewMapId(), ptrs, world_, planted, ids);
    return p;
  }

  // Initial map from keyframes 0 and 1, then keyframes 2 .. n-1 as a perfect
  // tracker proposes them. Returns every delta.
  std::vector<MapDelta> Run(LocalMapper* mapper, IdSource* ids, int n) {
    std::vector<MapDelta> deltas;
    deltas.push_back(mapper->Process(InitialProposal({0, 1}, ids)));
    for (frame_t f = 2; f < n; ++f) {
      deltas.push_back(mapper->Process(
          test::ProposeKeyframe(kfs_.at(f), *mapper->Snapshot(), truth_)));
    }
    return deltas;
  }

  std::unique_ptr<LocalMapper> MakeMapper(
      IdSource* ids, const LocalMapperOptions& options = LocalMapperOptions()) {
    return std::make_unique<LocalMapper>(options, world_.camera,
                                         world_.scale_factors, ids);
  }

  test::SyntheticWorld world_;
  std::map<frame_t, test::SyntheticKeyframe> kfs_;
  test::Truth truth_;
};

TEST_F(LocalMapperTest, BuildsAMapOfCorrectPoints) {
  IdSource ids;
  auto mapper = MakeMapper(&ids);
  EXPECT_EQ(mapper->Snapshot(), nullptr);
  Run(mapper.get(), &ids, 10);
  const MapSnapshot map = mapper->Snapshot();
  ASSERT_NE(map, nullptr);
  const size_t planted = map->NumPoints();
  EXPECT_GT(planted, 400u);

  std::vector<double> rel_errors;
  std::map<int, int> points_per_label;
  int wrong = 0;
  for (const auto& [pid, p] : map->points()) {
    const int label = truth_.LabelOf(p);
    if (label < 0) {
      ++wrong;
      continue;
    }
    ++points_per_label[label];
    const Keyframe& ref = map->keyframe(p.observations.begin()->first);
    const double depth = (ref.cam_from_world * p.position).z();
    rel_errors.push_back((p.position - world_.points[label]).norm() / depth);
  }
  EXPECT_EQ(wrong, 0) << "points from wrong matches";
  std::sort(rel_errors.begin(), rel_errors.end());
  EXPECT_LT(rel_errors[rel_errors.size() / 2], 0.01);
  EXPECT_LT(rel_errors[rel_errors.size() * 99 / 100], 0.05);
  int duplicated = 0;
  for (const auto& [label, n] : points_per_label) duplicated += n > 1;
  EXPECT_LT(duplicated, 0.02 * points_per_label.size());
  // Distractors and decoys observe nothing.
  for (const auto& [fid, kf] : map->keyframes()) {
    for (size_t i = 0; i < kf.point_ids.size(); ++i) {
      if (truth_.LabelOf(fid, static_cast<int>(i)) < 0) {
        EXPECT_EQ(kf.point_ids[i], kInvalidPoint3dId);
      }
    }
    // Local BA kept the (true) poses where they were.
    const Eigen::Vector3d true_center =
        kfs_.at(fid).true_cam_from_world.Inverse().translation;
    EXPECT_LT((kf.Center() - true_center).norm(), 0.02) << "keyframe " << fid;
  }
  const LocalMappingReport& r = mapper->LastReport();
  EXPECT_EQ(r.keyframe_id, 9);
  EXPECT_TRUE(r.local_ba.ran) << r.local_ba.skipped_reason;
}

TEST_F(LocalMapperTest, DeltasReproduceTheMap) {
  IdSource ids;
  auto mapper = MakeMapper(&ids);
  test::RecordSet records;
  for (const MapDelta& d : Run(mapper.get(), &ids, 10)) {
    EXPECT_EQ(d.map_id, mapper->ActiveMapId());
    // The lists are disjoint (so the database may apply them in any order).
    std::set<point3d_t> upserted;
    for (const MapPointRecord& r : d.upserted_points) upserted.insert(r.point_id);
    for (point3d_t pid : d.culled_points) EXPECT_FALSE(upserted.count(pid));
    std::set<std::pair<point3d_t, frame_t>> added;
    for (const Observation& o : d.added_observations) {
      added.insert({o.point_id, o.frame_id});
    }
    for (const auto& key : d.erased_observations) EXPECT_FALSE(added.count(key));
    for (frame_t f : d.erased_keyframes) {
      EXPECT_EQ(std::count(d.new_keyframes.begin(), d.new_keyframes.end(), f), 0);
    }
    records.Apply(d);
  }
  const Map& map = mapper->map(mapper->ActiveMapId());
  ASSERT_EQ(records.points.size(), map.NumPoints());
  size_t num_obs = 0;
  for (const auto& [pid, p] : map.points()) {
    ASSERT_TRUE(records.points.count(pid)) << pid;
    const MapPointRecord& r = records.points.at(pid);
    EXPECT_EQ(r.position, p.position);
    EXPECT_EQ(r.descriptor, p.descriptor);
    EXPECT_EQ(r.created_frame_id, p.first_keyframe);
    for (const auto& [fid, kp] : p.observations) {
      auto it = records.observations.find({pid, fid});
      ASSERT_NE(it, records.observations.end());
      EXPECT_EQ(it->second, kp);
      ++num_obs;
    }
  }
  EXPECT_EQ(records.observations.size(), num_obs);
  const std::vector<frame_t> ids_in_map = map.KeyframeIds();
  EXPECT_EQ(std::vector<frame_t>(records.keyframes.begin(),
                                 records.keyframes.end()),
            ids_in_map);
  for (frame_t f : ids_in_map) {
    ASSERT_TRUE(records.poses.count(f));
    EXPECT_EQ(records.poses.at(f).translation,
              map.keyframe(f).cam_from_world.translation);
  }
}

TEST_F(LocalMapperTest, SnapshotIsUnaffectedByLaterProcessing) {
  IdSource ids;
  auto mapper = MakeMapper(&ids);
  Run(mapper.get(), &ids, 4);
  const MapSnapshot old = mapper->Snapshot();
  const size_t num_points = old->NumPoints();
  const std::vector<frame_t> keyframes = old->KeyframeIds();
  std::map<point3d_t, Eigen::Vector3d> positions;
  for (const auto& [pid, p] : old->points()) positions[pid] = p.position;

  for (frame_t f = 4; f < 7; ++f) {
    mapper->Process(test::ProposeKeyframe(kfs_.at(f), *mapper->Snapshot(), truth_));
  }
  EXPECT_NE(mapper->Snapshot(), old);
  EXPECT_GT(mapper->Snapshot()->NumKeyframes(), old->NumKeyframes());
  EXPECT_EQ(old->NumPoints(), num_points);
  EXPECT_EQ(old->KeyframeIds(), keyframes);
  for (const auto& [pid, p] : old->points()) {
    EXPECT_EQ(p.position, positions.at(pid));
  }
  // Keyframes share their features with the live map.
  EXPECT_EQ(old->keyframe(0).features,
            mapper->Snapshot()->keyframe(0).features);
}

// A keyframe is published before its local bundle adjustment: the snapshot
// the callback sees holds the keyframe and its new points, and the points
// move afterwards (the adjustment ran on them); the final snapshot is
// published as before.
TEST_F(LocalMapperTest, PublishesTheKeyframesPointsBeforeItsBundleAdjustment) {
  IdSource ids;
  auto mapper = MakeMapper(&ids);
  std::vector<MapSnapshot> early;
  mapper->PublishBeforeLocalBundleAdjustment(
      [&] { early.push_back(mapper->Snapshot()); });
  mapper->Process(InitialProposal({0, 1}, &ids));
  EXPECT_TRUE(early.empty());  // An initial map is published once, as before.
  for (frame_t f = 2; f < 6; ++f) {
    const MapSnapshot before = mapper->Snapshot();
    mapper->Process(test::ProposeKeyframe(kfs_.at(f), *before, truth_));
    ASSERT_EQ(early.size(), static_cast<size_t>(f - 1));
    const MapSnapshot& mid = early.back();
    ASSERT_NE(mid, nullptr);
    EXPECT_NE(mid, before);
    EXPECT_NE(mid, mapper->Snapshot());
    EXPECT_TRUE(mid->HasKeyframe(f));
    EXPECT_FALSE(before->HasKeyframe(f));
    EXPECT_GT(mid->NumPoints(), before->NumPoints());
    EXPECT_GT(mapper->LastReport().num_created_points, 0);
    // Bundle adjustment moved points after the early snapshot.
    ASSERT_TRUE(mapper->LastReport().local_ba.ran);
    int moved = 0;
    for (const auto& [pid, p] : mid->points()) {
      if (mapper->Snapshot()->HasPoint(pid) &&
          mapper->Snapshot()->point(pid).position != p.position) {
        ++moved;
      }
    }
    EXPECT_GT(moved, 0);
  }
}

TEST_F(LocalMapperTest, Deterministic) {
  auto run = [&]() {
    IdSource ids;
    auto mapper = MakeMapper(&ids);
    return Run(mapper.get(), &ids, 8);
  };
  const std::vector<MapDelta> a = run();
  const std::vector<MapDelta> b = run();
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].upserted_points.size(), b[k].upserted_points.size());
    for (size_t i = 0; i < a[k].upserted_points.size(); ++i) {
      EXPECT_EQ(a[k].upserted_points[i].point_id,
                b[k].upserted_points[i].point_id);
      EXPECT_EQ(a[k].upserted_points[i].position,
                b[k].upserted_points[i].position);
    }
    EXPECT_EQ(a[k].culled_points, b[k].culled_points);
    EXPECT_EQ(a[k].erased_observations, b[k].erased_observations);
    EXPECT_EQ(a[k].added_observations.size(), b[k].added_observations.size());
    EXPECT_EQ(a[k].erased_keyframes, b[k].erased_keyframes);
    ASSERT_EQ(a[k].keyframe_poses.size(), b[k].keyframe_poses.size());
    for (size_t i = 0; i < a[k].keyframe_poses.size(); ++i) {
      EXPECT_EQ(a[k].keyframe_poses[i].second.translation,
                b[k].keyframe_poses[i].second.translation);
    }
  }
}

TEST_F(LocalMapperTest, CullsRecentPointsWithBadFoundRatio) {
  IdSource ids;
  auto mapper = MakeMapper(&ids);
  Run(mapper.get(), &ids, 3);
  // Points made from keyframe 2: half of them "visible but never found" in
  // ten tracked frames.
  const Map& map = mapper->map(mapper->ActiveMapId());
  std::vector<point3d_t> created;
  for (const auto& [pid, p] : map.points()) {
    if (p.first_keyframe == 2) created.push_back(pid);
  }
  std::sort(created.begin(), created.end());
  ASSERT_GT(created.size(), 50u);
  PointStatsProposal stats;
  stats.map_id = mapper->ActiveMapId();
  std::vector<point3d_t> bad, good;
  for (size_t k = 0; k < created.size(); ++k) {
    (k % 2 ? good : bad).push_back(created[k]);
  }
  for (int n = 0; n < 10; ++n) {
    stats.visible.insert(stats.visible.end(), bad.begin(), bad.end());
    stats.visible.insert(stats.visible.end(), good.begin(), good.end());
    stats.found.insert(stats.found.end(), good.begin(), good.end());
  }
  EXPECT_TRUE(mapper->Process(stats).empty());
  EXPECT_EQ(map.point(bad[0]).visible, 11);
  EXPECT_EQ(map.point(bad[0]).found, 1);

  const MapDelta d =
      mapper->Process(test::ProposeKeyframe(kfs_.at(3), map, truth_));
  const std::set<point3d_t> culled(d.culled_points.begin(),
                                   d.culled_points.end());
  for (point3d_t pid : bad) {
    EXPECT_FALSE(map.HasPoint(pid));
    EXPECT_TRUE(culled.count(pid)) << pid;
  }
  int good_left = 0;
  for (point3d_t pid : good) good_left += map.HasPoint(pid);
  EXPECT_GT(good_left, 0.9 * good.size());
  EXPECT_GE(mapper->LastReport().num_culled_recent_points,
            static_cast<int>(bad.size()));
}

TEST_F(LocalMapperTest, CullsRedundantKeyframesButNeverTheFirst) {
  // Keyframes revisiting the first two poses (a few mm off) make keyframes
  // 0 and 1 and the revisits redundant; only the first must survive.
  IdSource ids;
  auto mapper = MakeMapper(&ids);
  mapper->Process(InitialProposal({0, 1}, &ids));
  std::set<frame_t> erased;
  for (frame_t f = 20; f < 28; ++f) {
    Rigid3d pose = test::PathPose((f - 20) % 2);
    pose.translation += Eigen::Vector3d(0.004 * (f - 20), 0.002, 0);
    AddSyntheticKeyframe(f, pose);
    const MapDelta d = mapper->Process(
        test::ProposeKeyframe(kfs_.at(f), *mapper->Snapshot(), truth_));
    erased.insert(d.erased_keyframes.begin(), d.erased_keyframes.end());
  }
  const Map& map = mapper->map(mapper->ActiveMapId());
  EXPECT_TRUE(map.HasKeyframe(0));
  EXPECT_FALSE(erased.count(0));
  EXPECT_GE(erased.size(), 3u);
  for (frame_t f : erased) EXPECT_FALSE(map.HasKeyframe(f));
  EXPECT_EQ(map.NumKeyframes() + erased.size(), 10u);
}

TEST_F(LocalMapperTest, FusesDuplicatesAndFollowsMergedIds) {
  IdSource ids;
  auto mapper = MakeMapper(&ids);
  // Four keyframes; every second common point exists twice: once seen by
  // keyframes 0 and 1, once by 2 and 3.
  std::vector<const test::SyntheticKeyframe*> ptrs;
  for (frame_t f = 0; f < 4; ++f) ptrs.push_back(&kfs_.at(f));
  const std::vector<int> common = test::CommonLabels(ptrs);
  std::vector<int> shared, split;
  for (size_t k = 0; k < common.size(); ++k) {
    (k % 2 ? split : shared).push_back(common[k]);
  }
  InitialMapProposal init;
  init.map = test::MakeMapWithPoints(ids.NewMapId(), ptrs, world_, shared, &ids);
  std::map<int, std::pair<point3d_t, point3d_t>> pairs;  // label -> (a, b)
  for (int label : split) {
    point3d_t pid[2];
    for (int half = 0; half < 2; ++half) {
      MapPoint p;
      p.id = pid[half] = ids.NewPointId();
      p.position = world_.points[label];
      init.map.AddPoint(p);
      for (frame_t f : {2 * half, 2 * half + 1}) {
        const auto& t = kfs_.at(f).truth;
        init.map.AddObservation(
            p.id, f, static_cast<int>(std::find(t.begin(), t.end(), label) -
                                      t.begin()));
      }
    }
    pairs[label] = {pid[0], pid[1]};
  }
  mapper->Process(std::move(init));
  const MapDelta d =
      mapper->Process(test::ProposeKeyframe(kfs_.at(4), *mapper->Snapshot(), truth_));
  const Map& map = mapper->map(mapper->ActiveMapId());
  int merged = 0;
  std::map<point3d_t, point3d_t> gone_to;
  for (const auto& [label, ab] : pairs) {
    const bool a = map.HasPoint(ab.first), b = map.HasPoint(ab.second);
    if (a != b) {
      ++merged;
      gone_to[a ? ab.second : ab.first] = a ? ab.first : ab.second;
    }
  }
  EXPECT_GT(merged, 0.9 * pairs.size());
  const std::set<point3d_t> culled(d.culled_points.begin(), d.culled_points.end());
  for (const auto& [gone, survivor] : gone_to) EXPECT_TRUE(culled.count(gone));

  // A proposal made from the old snapshot names the merged-away points: the
  // mapper follows them to the survivors.
  KeyframeProposal stale = test::ProposeKeyframe(kfs_.at(5), map, truth_);
  std::map<int, point3d_t> expected;  // keypoint -> survivor
  for (size_t i = 0; i < stale.keyframe.point_ids.size(); ++i) {
    const int label = kfs_.at(5).truth[i];
    if (!pairs.count(label)) continue;
    const auto& [a, b] = pairs.at(label);
    const point3d_t gone = map.HasPoint(a) ? b : a;
    if (!gone_to.count(gone)) continue;
    stale.keyframe.point_ids[i] = gone;
    expected[static_cast<int>(i)] = gone_to.at(gone);
  }
  ASSERT_GT(expected.size(), 20u);
  mapper->Process(std::move(stale));
  EXPECT_EQ(mapper->LastReport().num_dropped_point_ids, 0);
  int followed = 0;
  for (const auto& [kp, survivor] : expected) {
    // Later steps may merge again (or drop an outlier); the keypoint should
    // still see that world point.
    const point3d_t now = map.keyframe(5).point_ids[kp];
    if (now == kInvalidPoint3dId) continue;
    followed += now == survivor ||
                truth_.LabelOf(map.point(now)) == kfs_.at(5).truth[kp];
  }
  EXPECT_GT(followed, 0.95 * expected.size());
}

TEST_F(LocalMapperTest, NewMapsBecomeActiveAndOldMapsStay) {
  IdSource ids;
  auto mapper = MakeMapper(&ids);
  Run(mapper.get(), &ids, 4);
  const map_t first = mapper->ActiveMapId();
  const size_t num_first = mapper->map(first).NumKeyframes();
  const MapDelta d = mapper->Process(InitialProposal({6, 7}, &ids));
  const map_t second = mapper->ActiveMapId();
  EXPECT_NE(first, second);
  EXPECT_EQ(d.map_id, second);
  EXPECT_EQ(d.new_keyframes, std::vector<frame_t>({6, 7}));
  EXPECT_EQ(d.upserted_points.size(), mapper->map(second).NumPoints());
  size_t num_obs = 0;
  for (const auto& [pid, p] : mapper->map(second).points()) {
    num_obs += p.observations.size();
  }
  EXPECT_EQ(d.added_observations.size(), num_obs);
  EXPECT_EQ(d.keyframe_poses.size(), 2u);
  EXPECT_TRUE(d.culled_points.empty() && d.erased_observations.empty());
  EXPECT_EQ(mapper->MapIds(), std::vector<map_t>({first, second}));
  EXPECT_EQ(mapper->Snapshot()->id(), second);
  EXPECT_EQ(mapper->map(first).NumKeyframes(), num_first);

  // The older map is published among the others.
  std::vector<MapSnapshot> others = mapper->Snapshots().others;
  ASSERT_EQ(others.size(), 1u);
  EXPECT_EQ(others[0]->id(), first);
  EXPECT_EQ(others[0]->NumKeyframes(), num_first);

  // A keyframe from recovery for the older map is mapped there; the
  // published snapshot stays the active map's, the other one is renewed.
  const MapSnapshot snapshot = mapper->Snapshot();
  KeyframeProposal old =
      test::ProposeKeyframe(kfs_.at(4), mapper->map(first), truth_);
  old.keyframe.from_recovery = true;
  const MapDelta od = mapper->Process(std::move(old));
  EXPECT_EQ(od.map_id, first);
  EXPECT_TRUE(mapper->map(first).HasKeyframe(4));
  EXPECT_EQ(mapper->Snapshot(), snapshot);
  others = mapper->Snapshots().others;
  ASSERT_EQ(others.size(), 1u);
  EXPECT_TRUE(others[0]->HasKeyframe(4));

  // The tracker's proposals for the older map (it relocalized there) make
  // it the active map again.
  PointStatsProposal stats;
  stats.map_id = first;
  mapper->Process(stats);
  EXPECT_EQ(mapper->ActiveMapId(), first);
  EXPECT_EQ(mapper->Snapshot()->id(), first);
  others = mapper->Snapshots().others;
  ASSERT_EQ(others.size(), 1u);
  EXPECT_EQ(others[0]->id(), second);
  // Both at once: the active one is Snapshot()'s.
  EXPECT_EQ(mapper->Snapshots().active, mapper->Snapshot());
}

TEST_F(LocalMapperTest, PointStatsSkipCulledPointsAndArePublishedOnRequest) {
  IdSource ids;
  LocalMapperOptions options;
  options.publish_after_point_stats = true;
  auto mapper = MakeMapper(&ids, options);
  mapper->Process(InitialProposal({0, 1}, &ids));
  const MapSnapshot before = mapper->Snapshot();
  const point3d_t pid = before->points().begin()->first;
  PointStatsProposal stats;
  stats.map_id = mapper->ActiveMapId();
  stats.visible = {pid, pid, 123456};
  stats.found = {pid, 123456};
  mapper->Process(stats);
  EXPECT_NE(mapper->Snapshot(), before);
  EXPECT_EQ(mapper->Snapshot()->point(pid).visible, 3);
  EXPECT_EQ(mapper->Snapshot()->point(pid).found, 2);
  EXPECT_EQ(before->point(pid).visible, 1);

  // By default a statistics update does not republish.
  IdSource ids2;
  auto quiet = MakeMapper(&ids2);
  quiet->Process(InitialProposal({0, 1}, &ids2));
  const MapSnapshot s = quiet->Snapshot();
  stats.map_id = quiet->ActiveMapId();
  stats.visible = {s->points().begin()->first};
  stats.found.clear();
  quiet->Process(stats);
  EXPECT_EQ(quiet->Snapshot(), s);
}

TEST_F(LocalMapperTest, SnapshotsCanBeReadFromAnotherThread) {
  IdSource ids;
  auto mapper = MakeMapper(&ids);
  std::atomic<bool> done{false};
  std::atomic<int> inconsistent{0};
  std::thread reader([&]() {
    while (!done) {
      const MapSnapshot s = mapper->Snapshot();
      if (!s) continue;
      for (const auto& [pid, p] : s->points()) {
        for (const auto& [fid, kp] : p.observations) {
          if (!s->HasKeyframe(fid) || s->keyframe(fid).point_ids[kp] != pid) {
            ++inconsistent;
          }
        }
      }
    }
  });
  Run(mapper.get(), &ids, 5);
  done = true;
  reader.join();
  EXPECT_EQ(inconsistent, 0);
}

TEST_F(LocalMapperTest, RejectsMisuse) {
  IdSource ids;
  LocalMapperOptions bad;
  bad.point_creation.max_parallax_cos = 2;
  EXPECT_THROW(MakeMapper(&ids, bad), CheckError);
  auto mapper = MakeMapper(&ids);
  KeyframeProposal orphan;
  orphan.map_id = 42;
  orphan.keyframe = kfs_.at(2).keyframe;
  EXPECT_THROW(mapper->Process(orphan), CheckError);
  mapper->Process(InitialProposal({0, 1}, &ids));
  // The same keyframe twice.
  KeyframeProposal again;
  again.map_id = mapper->ActiveMapId();
  again.keyframe = kfs_.at(1).keyframe;
  EXPECT_THROW(mapper->Process(again), CheckError);
}

}  // namespace
}  // namespace slamdb
