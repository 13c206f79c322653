#include "report/report_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "db/db_test_util.h"
#include "report/report_test_util.h"
#include "util/check.h"

namespace slamdb {
namespace {

using test::MakeEvaluation;
using test::MakeSource;
using test::TruePosition;

// 3 lost before the init, 3 recovered and 2 lost mid-run, 2 unrecoverable,
// 1 lost at the end.
const std::string kPattern = "LLLTTTTTTTTTTRRRLLTTTTTTTTTTUUTTTTTTTTTTL";

int Count(char c) { return static_cast<int>(std::count(kPattern.begin(), kPattern.end(), c)); }

TEST(BuildReportRun, FiguresAreTheEvaluationsAndTheRowsWithoutGroundTruth) {
  const ReportSource source = MakeSource(kPattern);
  const ReportEvaluation eval = MakeEvaluation(source, false);
  const ReportRun run = BuildReportRun(source, eval, "A: run.db");
  const ReportFigures& f = run.figures;
  EXPECT_EQ(run.label, "A: run.db");
  EXPECT_FALSE(run.has_ground_truth());
  EXPECT_EQ(f.frames, static_cast<int64_t>(kPattern.size()));
  EXPECT_EQ(f.tracked, Count('T'));
  EXPECT_EQ(f.recovered, Count('R'));
  EXPECT_EQ(f.untracked, Count('L') + Count('U'));
  EXPECT_EQ(f.unrecoverable, Count('U'));
  EXPECT_EQ(f.online_tcr, eval.tcr.online_tcr);
  EXPECT_EQ(f.overall_tcr, eval.tcr.overall_tcr);
  EXPECT_FALSE(f.ate_rmse_m.has_value());
  EXPECT_FALSE(f.rpe_trans_rmse_m.has_value());
  EXPECT_EQ(f.maps, eval.summary.maps);
  EXPECT_EQ(f.keyframes, eval.summary.keyframes);
  EXPECT_EQ(f.map_points, eval.summary.map_points);
  EXPECT_EQ(f.mean_track_ms, eval.summary.mean_track_ms);

  int64_t keyframes = 0, kept = 0;
  double recover_sum = 0;
  int recover_n = 0;
  for (const FrameRow& row : source.frames) {
    keyframes += row.is_keyframe;
    if (row.recover_ms) {
      recover_sum += *row.recover_ms;
      ++recover_n;
    }
  }
  for (const MapPointRecord& p : source.points) kept += !p.culled;
  EXPECT_GT(keyframes, 0);
  EXPECT_EQ(recover_n, Count('R') + Count('U'));
  EXPECT_EQ(f.recover_frames, recover_n);
  EXPECT_DOUBLE_EQ(*f.mean_recover_ms, recover_sum / recover_n);

  // Without ground truth: posed frames at their estimate, the others not drawn.
  ASSERT_EQ(run.frames.size(), kPattern.size());
  for (size_t i = 0; i < kPattern.size(); ++i) {
    const ReportFrame& fr = run.frames[i];
    const bool posed = kPattern[i] == 'T' || kPattern[i] == 'R';
    EXPECT_EQ(fr.position_source, posed ? PlotPosition::kEstimate : PlotPosition::kNone) << i;
    if (posed) {
      EXPECT_TRUE(fr.position.isApprox(test::MapFromWorld() * TruePosition(static_cast<int>(i)),
                                       1e-9))
          << i;
    }
    EXPECT_FALSE(fr.ate_error.has_value());
  }
  EXPECT_TRUE(run.ground_truth_positions.empty());
  ASSERT_EQ(run.maps.size(), 1u);
  EXPECT_EQ(run.maps[0].posed_frames, Count('T') + Count('R'));
  EXPECT_EQ(run.maps[0].keyframes, keyframes);
  EXPECT_EQ(run.maps[0].points, kept);
  EXPECT_FALSE(run.maps[0].aligned);
}

TEST(BuildReportRun, WithGroundTruthTheEstimateIsDrawnAlignedAndLossesOnTheGroundTruth) {
  const ReportSource source = MakeSource(kPattern);
  const ReportEvaluation eval = MakeEvaluation(source, true);
  const ReportRun run = BuildReportRun(source, eval, "run");
  ASSERT_TRUE(eval.trajectory->ate.has_value());
  EXPECT_EQ(run.figures.ate_rmse_m, eval.trajectory->ate->rmse);
  EXPECT_EQ(run.figures.ate_recovered_rmse_m, eval.trajectory->ate_recovered->rmse);
  EXPECT_EQ(run.figures.ate_tracked_rmse_m, eval.trajectory->ate_tracked->rmse);
  EXPECT_EQ(run.figures.rpe_trans_rmse_m, eval.trajectory->rpe->trans_rmse);
  EXPECT_EQ(run.figures.rpe_rot_rmse_deg, eval.trajectory->rpe->rot_rmse_deg);
  EXPECT_EQ(run.figures.scale, eval.trajectory->scale);
  EXPECT_EQ(run.figures.matched, static_cast<size_t>(Count('T') + Count('R')));
  EXPECT_LT(*run.figures.ate_rmse_m, 1e-9);  // Exact poses up to a Sim(3).
  EXPECT_TRUE(run.maps[0].aligned);
  EXPECT_NEAR(*run.maps[0].scale, 1 / 0.4, 1e-9);
  for (size_t i = 0; i < kPattern.size(); ++i) {
    const ReportFrame& fr = run.frames[i];
    const bool posed = kPattern[i] == 'T' || kPattern[i] == 'R';
    EXPECT_EQ(fr.position_source, posed ? PlotPosition::kAligned : PlotPosition::kGroundTruth)
        << i;
    // Aligned estimate and ground truth coincide here.
    EXPECT_LT((fr.position - TruePosition(static_cast<int>(i))).norm(), 1e-9) << i;
    EXPECT_EQ(fr.ate_error.has_value(), posed) << i;
  }
  // The ground truth within the run's span only (it is 10 poses longer on
  // both ends).
  ASSERT_EQ(run.ground_truth_positions.size(), kPattern.size());
  EXPECT_LT((run.ground_truth_positions.front() - TruePosition(0)).norm(), 1e-12);
}

// The 3-D view: every frame's camera where the trajectory plots draw it, with
// its orientation, and the map points through the same alignment.
TEST(BuildReportRun, CamerasAndMapPointsOfThe3dViewWithGroundTruth) {
  const ReportSource source = MakeSource(kPattern);
  const ReportRun run = BuildReportRun(source, MakeEvaluation(source, true), "run");
  for (size_t i = 0; i < kPattern.size(); ++i) {
    const ReportFrame& fr = run.frames[i];
    const Rigid3d truth = test::TrueWorldFromCam(static_cast<int>(i));
    // Aligned estimates (exact up to the Sim(3)) and ground-truth poses of
    // the lost frames alike: the true orientation.
    EXPECT_LT(fr.rotation.angularDistance(truth.rotation), 1e-9) << i;
    EXPECT_LT((fr.position - truth.translation).norm(), 1e-9) << i;
  }
  // One point kept per keyframe, all in the aligned map 0, shown where the
  // ground truth has them.
  const ReportPointCloud& cloud = run.cloud;
  EXPECT_EQ(cloud.points, run.figures.map_points);
  EXPECT_EQ(cloud.drawable, cloud.points);
  ASSERT_EQ(static_cast<int64_t>(cloud.positions.size()), cloud.points);
  ASSERT_GT(cloud.points, 3);
  size_t k = 0;
  for (const MapPointRecord& p : source.points) {
    if (p.culled) continue;
    ASSERT_LT(k, cloud.positions.size());
    EXPECT_LT((cloud.positions[k] - test::TruePointPosition(p.created_frame_id, 0)).norm(), 1e-9)
        << p.point_id;
    EXPECT_EQ(cloud.map_ids[k], 0);
    ++k;
  }
}

TEST(BuildReportRun, CamerasOfThe3dViewWithoutGroundTruthAreTheEstimates) {
  const ReportSource source = MakeSource(kPattern);
  const ReportRun run = BuildReportRun(source, MakeEvaluation(source, false), "run");
  for (size_t i = 0; i < kPattern.size(); ++i) {
    const ReportFrame& fr = run.frames[i];
    const FrameRow& row = source.frames[i];
    if (!row.cam_from_world) {
      EXPECT_EQ(fr.position_source, PlotPosition::kNone) << i;
      continue;
    }
    // The camera centre -R^T t and the rotation R^T of cam_from_world.
    const Eigen::Matrix3d r = row.cam_from_world->rotation.toRotationMatrix();
    EXPECT_LT((fr.position - (-r.transpose() * row.cam_from_world->translation)).norm(), 1e-9)
        << i;
    EXPECT_LT((fr.rotation.toRotationMatrix() - r.transpose()).norm(), 1e-9) << i;
  }
  // Points in the map's own coordinates.
  ASSERT_FALSE(run.cloud.positions.empty());
  EXPECT_LT((run.cloud.positions[0] - test::MapFromWorld() * test::TruePointPosition(
                                          source.points[0].created_frame_id, 0))
                .norm(),
            1e-12);
}

// Many points: an even, deterministic subsample by point_id, at most
// max_points, of the points not culled in aligned maps.
TEST(BuildReportPointCloud, SubsamplesEvenlyAndLeavesOutUnalignedMaps) {
  const ReportSource source = MakeSource(kPattern);
  const std::optional<TrajectoryEval> eval = MakeEvaluation(source, true).trajectory;
  ASSERT_TRUE(eval.has_value());
  std::vector<MapPointRecord> points;
  for (int i = 0; i < 1000; ++i) {
    MapPointRecord p;
    p.point_id = static_cast<point3d_t>(i);
    p.map_id = i % 10 == 9 ? 7 : 0;  // Map 7 has no alignment.
    p.culled = i % 10 == 3;
    p.position = Eigen::Vector3d(i, 0, 0);
    points.push_back(p);
  }
  // Input order does not matter.
  std::vector<MapPointRecord> reversed(points.rbegin(), points.rend());
  const ReportPointCloud a = BuildReportPointCloud(points, eval, 80);
  const ReportPointCloud b = BuildReportPointCloud(reversed, eval, 80);
  EXPECT_EQ(a.points, 900);
  EXPECT_EQ(a.drawable, 800);
  ASSERT_EQ(a.positions.size(), 80u);
  ASSERT_EQ(b.positions.size(), 80u);
  const Sim3d& gt_from_map = *eval->maps.at(0).gt_from_estimate;
  const Sim3d map_from_gt = gt_from_map.Inverse();
  std::vector<int> ids;
  for (size_t k = 0; k < a.positions.size(); ++k) {
    EXPECT_EQ(a.positions[k], b.positions[k]) << k;
    EXPECT_EQ(a.map_ids[k], 0) << k;
    ids.push_back(static_cast<int>(std::lround((map_from_gt * a.positions[k]).x())));
  }
  // Every 10th of the 800 drawable ones (ids 0, 1, 2, 4, ... 8 of each ten).
  EXPECT_EQ(ids.front(), 0);
  EXPECT_TRUE(std::is_sorted(ids.begin(), ids.end()));
  EXPECT_EQ(std::adjacent_find(ids.begin(), ids.end()), ids.end());
  for (int id : ids) {
    EXPECT_NE(id % 10, 3) << id;
    EXPECT_NE(id % 10, 9) << id;
  }
  EXPECT_GE(ids.back(), 985);
  // Below the bound: all of them; without ground truth, every map's.
  EXPECT_EQ(BuildReportPointCloud(points, eval, 800).positions.size(), 800u);
  EXPECT_EQ(BuildReportPointCloud(points, eval, 5000).positions.size(), 800u);
  const ReportPointCloud no_gt = BuildReportPointCloud(points, std::nullopt, 5000);
  EXPECT_EQ(no_gt.drawable, 900);
  ASSERT_EQ(no_gt.positions.size(), 900u);
  EXPECT_EQ(no_gt.positions[8], Eigen::Vector3d(9, 0, 0));  // Map 7, as stored.
  EXPECT_EQ(BuildReportPointCloud(points, std::nullopt, 0).positions.size(), 0u);
}

// BuildReportRun keeps at most kReportViewMaxPoints by default.
TEST(BuildReportRun, KeepsAtMostTheViewsPointBound) {
  ReportSource source = MakeSource(kPattern);
  const size_t n = kReportViewMaxPoints + 5000;
  for (size_t i = source.points.size(); i < n; ++i) {
    MapPointRecord p;
    p.point_id = static_cast<point3d_t>(i);
    p.map_id = 0;
    p.created_frame_id = 40;
    source.points.push_back(p);
  }
  ReportEvaluation eval = MakeEvaluation(source, true);
  const ReportRun run = BuildReportRun(source, eval, "run");
  EXPECT_EQ(run.cloud.positions.size(), kReportViewMaxPoints);
  EXPECT_GT(run.cloud.drawable, static_cast<int64_t>(kReportViewMaxPoints));
  EXPECT_EQ(BuildReportRun(source, eval, "run", 100).cloud.positions.size(), 100u);
}

TEST(BuildReportRun, MapsAtTheEndAndMerges) {
  ReportSource source = MakeSource(kPattern);
  source.maps.push_back({1, 18, MapReason::kReinit});
  MapMergeRecord merge;
  merge.from_map_id = 1;
  merge.into_map_id = 0;
  merge.frame_id = 25;
  merge.into_keyframe_id = 10;
  merge.into_from_from.scale = 0.5;
  source.merges.push_back(merge);
  const ReportRun run = BuildReportRun(source, MakeEvaluation(source, false), "run");
  EXPECT_EQ(run.figures.maps_at_end, 1);
  ASSERT_EQ(run.figures.merges.size(), 1u);
  EXPECT_EQ(run.figures.merges[0].into_from_from.scale, 0.5);
  ASSERT_EQ(run.maps.size(), 2u);
  EXPECT_EQ(run.maps[0].merged_into, kInvalidMapId);
  EXPECT_EQ(run.maps[1].merged_into, 0);
  EXPECT_EQ(run.maps[1].merged_at_frame, 25);
}

// From a database: the run's merges and the maps_at_end view.
TEST(ReadReportSource, ReadsTheMergesAndTheMapsAtTheEnd) {
  Database db(":memory:", Database::Mode::kCreate);
  test::WriteSmallRunHeader(&db);
  db.WriteMap({1, 2, MapReason::kReinit});
  for (frame_t i = 0; i < 4; ++i) {
    FrameRecord f;
    f.frame_id = i;
    f.camera_id = 1;
    f.timestamp = 0.1 * static_cast<double>(i);
    f.image_path = std::to_string(i) + ".png";
    f.status = FrameStatus::kTracked;
    f.map_id = i < 2 ? 0 : 1;
    f.cam_from_world = Rigid3d();
    db.WriteFrame(f);
  }
  MapMergeRecord merge;
  merge.from_map_id = 1;
  merge.into_map_id = 0;
  merge.frame_id = 3;
  merge.into_keyframe_id = 0;
  merge.into_from_from.scale = 2;
  db.WriteMapMerge(merge);
  const ReportSource source = ReadReportSource(db);
  ASSERT_EQ(source.merges.size(), 1u);
  EXPECT_EQ(source.merges[0].frame_id, 3);
  ASSERT_EQ(source.maps_at_end.size(), 1u);
  EXPECT_EQ(source.maps_at_end[0].map_id, 0);
  EXPECT_EQ(source.maps_at_end[0].frames, 4);
  for (const FrameRow& row : source.frames) EXPECT_EQ(row.map_id, 0);
}

// The frame rows and events of `source` written to a new database file at
// `path` (the schema of schema/slamdb.sql), read back as the report reads a
// run.
ReportSource WriteAndReadBack(const ReportSource& source, const std::string& path) {
  {
    Database db(path, Database::Mode::kCreate);
    test::WriteSmallRunHeader(&db);  // Map 0 among them.
    for (const FrameRow& row : source.frames) {
      FrameRecord f;
      f.frame_id = row.frame_id;
      f.timestamp = row.timestamp;
      f.image_path = row.image_path;
      f.status = row.status;
      f.reason = row.reason;
      f.map_id = row.map_id;
      f.cam_from_world = row.cam_from_world;
      f.num_matched_points = row.num_matched_points;
      f.track_ms = *row.track_ms;
      f.is_keyframe = row.is_keyframe;
      db.WriteFrame(f);
    }
    for (const EventRecord& e : source.events) db.WriteEvent(e);
  }
  const Database db(path, Database::Mode::kReadOnly);
  return ReadReportSource(db);
}

// 5 lost frames, 200 tracked, 10 lost, 200 tracked: 400 matched poses, 4
// windows of 100; the estimate's scale halves from frame 215 (the first of
// the second block), so the ground truth's scale over it doubles.
const std::string kDriftPattern =
    std::string(5, 'L') + std::string(200, 'T') + std::string(10, 'L') + std::string(200, 'T');
constexpr size_t kDriftFrom = 215;

TEST(BuildReportRun, WindowScalesOfARunWhoseScaleHalvesHalfway) {
  test::TempPath path("report_drift");
  const ReportSource source =
      WriteAndReadBack(MakeSource(kDriftPattern, 0.5, kDriftFrom), path.path());
  ASSERT_EQ(source.frames.size(), kDriftPattern.size());
  const ReportEvaluation eval = MakeEvaluation(source, true);
  const ReportRun run = BuildReportRun(source, eval, "drift");
  const ScaleConsistency& c = eval.trajectory->consistency;
  ASSERT_EQ(run.window_scales.size(), 4u);
  ASSERT_TRUE(c.gt_from_estimate.has_value());
  const double global = c.gt_from_estimate->scale;
  // The windows' frames: posed frames 0-99, 100-199, 200-299, 300-399.
  const std::vector<std::pair<frame_t, frame_t>> frames = {
      {5, 104}, {105, 204}, {215, 314}, {315, 414}};
  // MapFromWorld's scale is 0.4: the ground truth is 2.5 times the estimate,
  // then 5 times.
  const std::vector<double> scales = {2.5, 2.5, 5.0, 5.0};
  for (size_t k = 0; k < 4; ++k) {
    const ReportWindowScale& w = run.window_scales[k];
    EXPECT_EQ(w.first_frame, frames[k].first) << k;
    EXPECT_EQ(w.last_frame, frames[k].second) << k;
    EXPECT_EQ(w.poses, 100u) << k;
    EXPECT_EQ(w.start_time, test::FrameTime(static_cast<int>(frames[k].first))) << k;
    EXPECT_EQ(w.end_time, test::FrameTime(static_cast<int>(frames[k].second))) << k;
    ASSERT_TRUE(w.scale.has_value()) << k;
    EXPECT_NEAR(*w.scale, scales[k], 1e-9) << k;
    EXPECT_EQ(w.scale, c.windows[k].scale) << k;
    ASSERT_TRUE(w.relative_scale.has_value()) << k;
    EXPECT_DOUBLE_EQ(*w.relative_scale, *w.scale / global) << k;
  }
  EXPECT_NEAR(*run.window_scales[2].relative_scale / *run.window_scales[1].relative_scale, 2.0,
              1e-9);
  // The global scale lies between the halves': the first below 1, the second above.
  EXPECT_LT(*run.window_scales[0].relative_scale, 1.0);
  EXPECT_GT(*run.window_scales[3].relative_scale, 1.0);
  // The summary figures are slamdb_eval's.
  const ReportFigures& f = run.figures;
  EXPECT_EQ(f.global_scale, global);
  EXPECT_NEAR(*f.window_scale_ratio, 2.0, 1e-9);
  EXPECT_EQ(f.window_scale_ratio, c.scale_ratio);
  EXPECT_EQ(f.window_scale_min, c.min_window_scale);
  EXPECT_EQ(f.window_scale_max, c.max_window_scale);
  ASSERT_TRUE(f.displacement_rmse_m.has_value());
  EXPECT_EQ(f.displacement_rmse_m, c.displacement_rmse);
  EXPECT_GT(*f.displacement_rmse_m, 0.01);  // A Sim(3) cannot fit both halves.
  EXPECT_EQ(f.stretches, c.stretches);
  EXPECT_EQ(f.counted_stretches, c.counted_stretches);
  EXPECT_EQ(f.short_stretches, c.short_stretches);
  EXPECT_EQ(f.short_stretch_share, c.short_stretch_share);
}

TEST(BuildReportRun, WindowScalesWithoutDriftAreOneAndAbsentWithoutGroundTruth) {
  const ReportSource source = MakeSource(kDriftPattern);
  const ReportRun run = BuildReportRun(source, MakeEvaluation(source, true), "steady");
  ASSERT_EQ(run.window_scales.size(), 4u);
  for (const ReportWindowScale& w : run.window_scales) {
    EXPECT_NEAR(*w.relative_scale, 1.0, 1e-9) << w.first_frame;
  }
  EXPECT_NEAR(*run.figures.window_scale_ratio, 1.0, 1e-9);
  EXPECT_LT(*run.figures.displacement_rmse_m, 1e-9);
  EXPECT_EQ(run.figures.short_stretch_share, 0.0);

  const ReportRun no_gt = BuildReportRun(source, MakeEvaluation(source, false), "no gt");
  EXPECT_TRUE(no_gt.window_scales.empty());
  EXPECT_FALSE(no_gt.figures.window_scale_ratio.has_value());
  EXPECT_FALSE(no_gt.figures.global_scale.has_value());
  EXPECT_FALSE(no_gt.figures.displacement_rmse_m.has_value());
  EXPECT_FALSE(no_gt.figures.short_stretch_share.has_value());
}

TEST(BuildReportRun, PointsPerFrameAreCumulative) {
  const ReportSource source = MakeSource(kPattern);
  const ReportRun run = BuildReportRun(source, MakeEvaluation(source, false), "run");
  int64_t created = 0, kept = 0;
  for (size_t i = 0; i < run.frames.size(); ++i) {
    for (const MapPointRecord& p : source.points) {
      if (p.created_frame_id == static_cast<frame_t>(i)) {
        ++created;
        kept += !p.culled;
      }
    }
    EXPECT_EQ(run.frames[i].points_created, created) << i;
    EXPECT_EQ(run.frames[i].points_kept, kept) << i;
  }
  EXPECT_EQ(run.frames.back().points_kept, run.figures.map_points);
}

TEST(BuildReportRun, RejectsAnEvaluationOfOtherRows) {
  const ReportSource source = MakeSource(kPattern);
  ReportEvaluation eval = MakeEvaluation(source, false);
  eval.poses.pop_back();
  EXPECT_THROW(BuildReportRun(source, eval, "run"), CheckError);
  eval = MakeEvaluation(source, false);
  eval.poses[3].timestamp += 1;
  EXPECT_THROW(BuildReportRun(source, eval, "run"), CheckError);
  eval = MakeEvaluation(source, false);
  eval.tcr.frames += 1;
  EXPECT_THROW(BuildReportRun(source, eval, "run"), CheckError);
}

TEST(FindLossStretches, StretchesWithTheirCountsReasonsAndEnds) {
  ReportSource source = MakeSource(kPattern);
  source.events.push_back({EventType::kLost, 16, 0, ""});
  source.events.push_back({EventType::kRelocalization, 18, 0, "keyframe 10"});
  const ReportRun run = BuildReportRun(source, MakeEvaluation(source, false), "run");
  const std::vector<LossStretch>& s = run.loss_stretches;
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s[0].first, 0);
  EXPECT_EQ(s[0].last, 2);
  EXPECT_EQ(s[0].lost, 3);
  EXPECT_EQ(s[0].ended_by, "init at frame 3");
  EXPECT_EQ(s[1].first, 13);
  EXPECT_EQ(s[1].last, 17);
  EXPECT_EQ(s[1].frames, 5);
  EXPECT_EQ(s[1].recovered, 3);
  EXPECT_EQ(s[1].lost, 2);
  EXPECT_EQ(s[1].tracker_reasons, std::vector<FailureReason>{FailureReason::kTooFewMatches});
  EXPECT_EQ(s[1].ended_by, "relocalization at frame 18");
  EXPECT_EQ(s[2].first, 28);
  EXPECT_EQ(s[2].unrecoverable, 2);
  // The tracker's reason, not the recovery worker's.
  EXPECT_EQ(s[2].tracker_reasons, std::vector<FailureReason>{FailureReason::kTrackingFailed});
  EXPECT_EQ(s[2].ended_by, "tracked again at frame 30");
  EXPECT_EQ(s[3].first, static_cast<frame_t>(kPattern.size() - 1));
  EXPECT_EQ(s[3].ended_by, "end of run");
}

TEST(FindLossStretches, TheReferenceFrameOfALaterReinitializationEndsAStretch) {
  // Frames 6-7 lost; frame 8 is the reference of map 1, made at frame 10.
  ReportSource source = MakeSource("TTTTTTLLTLTTTT");
  source.frames[8].map_id = 1;
  source.frames[10].map_id = 1;
  source.maps.push_back({1, 10, MapReason::kReinit});
  source.events.push_back({EventType::kReinit, 10, 1, "reference frame 8"});
  ReportEvaluation eval = MakeEvaluation(source, false);
  for (EvalPose& p : eval.poses) {
    if (p.timestamp == source.frames[8].timestamp || p.timestamp == source.frames[10].timestamp)
      p.map_id = 1;
  }
  const ReportRun run = BuildReportRun(source, eval, "run");
  ASSERT_EQ(run.loss_stretches.size(), 2u);
  EXPECT_EQ(run.loss_stretches[0].ended_by, "reinit at frame 10 (frame 8 its reference frame)");
  EXPECT_EQ(run.loss_stretches[1].ended_by, "reinit at frame 10");
}

TEST(FindLossStretches, NoneWhenEverythingIsTracked) {
  const ReportSource source = MakeSource("TTTTTTTT");
  EXPECT_TRUE(BuildReportRun(source, MakeEvaluation(source, false), "run").loss_stretches.empty());
}

TEST(TrackerReason, IsTheLostReasonOnceRecoveredOrGivenUp) {
  ReportFrame f;
  f.status = FrameStatus::kLost;
  f.reason = FailureReason::kTooFewFeatures;
  EXPECT_EQ(TrackerReason(f), FailureReason::kTooFewFeatures);
  f.status = FrameStatus::kUnrecoverable;
  f.reason = FailureReason::kPnpFailed;
  f.lost_reason = FailureReason::kTrackingFailed;
  EXPECT_EQ(TrackerReason(f), FailureReason::kTrackingFailed);
  f.status = FrameStatus::kTracked;
  EXPECT_EQ(TrackerReason(f), FailureReason::kNone);
}

TEST(PlotAxes, PrincipalDirectionsBySpreadWithPositiveLargestComponent) {
  // Spread 5 along -y, 2 along x, 0.5 along z.
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 50; ++i) {
    const double a = 0.13 * i;
    points.push_back({2 * std::cos(a), -5 * std::sin(1.7 * a), 0.5 * std::sin(5.1 * a)});
  }
  const Eigen::Matrix3d axes = PlotAxes(points);
  EXPECT_TRUE((axes * axes.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-9));
  EXPECT_NEAR(std::abs(axes(0, 1)), 1, 0.05);
  EXPECT_NEAR(std::abs(axes(1, 0)), 1, 0.05);
  EXPECT_NEAR(std::abs(axes(2, 2)), 1, 0.05);
  for (int k = 0; k < 3; ++k) {
    Eigen::Index largest = 0;
    axes.row(k).cwiseAbs().maxCoeff(&largest);
    EXPECT_GT(axes(k, largest), 0) << k;
  }
  EXPECT_TRUE(PlotAxes({}).isIdentity());
  EXPECT_TRUE(PlotAxes({Eigen::Vector3d(1, 2, 3)}).isIdentity());
}

}  // namespace
}  // namespace slamdb
