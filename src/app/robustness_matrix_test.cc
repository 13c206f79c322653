#include "app/robustness_matrix.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "util/check.h"
#include "util/yaml.h"

namespace slamdb {
namespace {

// vamr_desk's and kitti00_200's length and rate.
constexpr SequenceTiming kDesk{736, 30};
constexpr SequenceTiming kKitti{200, 10};

std::vector<PerturbSpec> Parsed(const std::vector<std::string>& specs) {
  std::vector<PerturbSpec> out;
  for (const std::string& s : specs) out.push_back(ParsePerturbSpec(s));
  return out;
}

TEST(RobustnessMatrix, KindsParseAloneAndCombined) {
  EXPECT_TRUE(ParseMatrixKind("none").parts.empty());
  const MatrixKind one = ParseMatrixKind("occlusion");
  ASSERT_EQ(one.parts.size(), 1u);
  EXPECT_EQ(one.parts[0], PerturbKind::kOcclusion);
  const MatrixKind three = ParseMatrixKind("standby+blur+object");
  EXPECT_EQ(three.name, "standby+blur+object");
  EXPECT_EQ(three.parts, (std::vector<PerturbKind>{PerturbKind::kStandby, PerturbKind::kBlur,
                                                   PerturbKind::kObject}));
  for (const std::string& name : DefaultMatrixKinds()) EXPECT_NO_THROW(ParseMatrixKind(name));
}

TEST(RobustnessMatrix, UnknownOrRepeatedKindIsAnErrorNamingIt) {
  try {
    ParseMatrixKind("blur+smoke");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown kind 'smoke' in 'blur+smoke'"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ParseMatrixKind("blur+blur"), InputError);
  EXPECT_THROW(ParseMatrixKind("+"), InputError);
}

TEST(RobustnessMatrix, OnlyKindsThatDrawRandomNumbersUseTheSeed) {
  // perturb.cc draws for standby's jitter, dark and noise's noise and the
  // object's texture; rotation, blur and occlusion are fixed.
  for (const char* name : {"standby", "dark", "noise", "object", "blur+object", "dark+occlusion"}) {
    EXPECT_TRUE(MatrixKindUsesSeed(ParseMatrixKind(name))) << name;
  }
  for (const char* name : {"none", "rotation", "blur", "occlusion", "rotation+blur+occlusion"}) {
    EXPECT_FALSE(MatrixKindUsesSeed(ParseMatrixKind(name))) << name;
  }
}

TEST(RobustnessMatrix, MediumStrengthIsTheRecoveryBenchSpecAtFortyPercent) {
  // tools/recovery_bench.sh: blur:300:45:12, dark:300:45:0.03,
  // occlusion:300:60:0.97, object:300:90:0.6, rotation:0:45:15,
  // standby:0:60; here at 40% of 736 frames = 294.
  EXPECT_EQ(MatrixSpecs(ParseMatrixKind("blur"), 2, kDesk, "desk"),
            std::vector<std::string>{"blur:294:45:12"});
  EXPECT_EQ(MatrixSpecs(ParseMatrixKind("dark"), 2, kDesk, "desk"),
            std::vector<std::string>{"dark:294:45:0.03"});
  EXPECT_EQ(MatrixSpecs(ParseMatrixKind("occlusion"), 2, kDesk, "desk"),
            std::vector<std::string>{"occlusion:294:60:0.97"});
  EXPECT_EQ(MatrixSpecs(ParseMatrixKind("object"), 2, kDesk, "desk"),
            std::vector<std::string>{"object:294:90:0.6"});
  EXPECT_EQ(MatrixSpecs(ParseMatrixKind("rotation"), 2, kDesk, "desk"),
            std::vector<std::string>{"rotation:0:45:15"});
  EXPECT_EQ(MatrixSpecs(ParseMatrixKind("standby"), 2, kDesk, "desk"),
            std::vector<std::string>{"standby:0:60:0.3"});
  // moving_object_bench.sh's object on kitti00_200 (10 Hz): 30 frames, 0.35.
  EXPECT_EQ(MatrixSpecs(ParseMatrixKind("object"), 1, kKitti, "kitti"),
            std::vector<std::string>{"object:80:30:0.35"});
  EXPECT_TRUE(MatrixSpecs(ParseMatrixKind("none"), 0, kDesk, "desk").empty());
}

TEST(RobustnessMatrix, StrengthsGrowFromMildToStrong) {
  for (PerturbKind k : {PerturbKind::kStandby, PerturbKind::kRotation, PerturbKind::kBlur,
                        PerturbKind::kNoise, PerturbKind::kOcclusion, PerturbKind::kObject}) {
    for (int s = 1; s < 3; ++s) {
      const MatrixStrength a = MatrixStrengthOf(k, s), b = MatrixStrengthOf(k, s + 1);
      EXPECT_GE(b.seconds, a.seconds) << PerturbKindName(k);
      EXPECT_GE(b.param, a.param) << PerturbKindName(k);
      EXPECT_TRUE(b.seconds > a.seconds || b.param > a.param) << PerturbKindName(k);
    }
  }
  // Darker is a smaller gain.
  EXPECT_GT(MatrixStrengthOf(PerturbKind::kDark, 1).param,
            MatrixStrengthOf(PerturbKind::kDark, 3).param);
  EXPECT_THROW(MatrixStrengthOf(PerturbKind::kBlur, 4), CheckError);
  EXPECT_NE(MatrixStrengthTable().find("| blur | sigma_px | 6, 1.5 s | 12, 1.5 s | 24, 1.5 s | no |"),
            std::string::npos)
      << MatrixStrengthTable();
}

// Every default kind at every strength on both sequences: valid for
// slamdb_perturb (inside, non-overlapping), and where PerturbedOutputFrames
// says its frames land is where slamdb_perturb's plan puts them.
TEST(RobustnessMatrix, EverySpecFitsTheSequenceAndTheOutputFramesMatchThePlan) {
  for (const SequenceTiming& t : {kDesk, kKitti}) {
    std::vector<double> timestamps;
    for (int i = 0; i < t.frames; ++i) timestamps.push_back(i / t.fps);
    for (const std::string& name : DefaultMatrixKinds()) {
      const MatrixKind kind = ParseMatrixKind(name);
      for (int s = 1; s <= 3; ++s) {
        const std::vector<std::string> texts = MatrixSpecs(kind, s, t, "seq");
        ASSERT_EQ(texts.size(), kind.parts.size()) << name;
        const std::vector<PerturbSpec> specs = Parsed(texts);
        EXPECT_NO_THROW(ValidatePerturbSpecs(specs, t.frames)) << name << " " << s;
        // In-place events sit after the first 25% of the sequence (a map
        // exists by then), one untouched frame at least between two.
        for (size_t i = 0; i < specs.size(); ++i) {
          if (PerturbKindInserts(specs[i].kind) && i == 0) {
            EXPECT_EQ(specs[i].first, 0) << texts[i];
            continue;
          }
          EXPECT_GE(specs[i].first, t.frames / 4) << texts[i];
          if (i > 0 && !PerturbKindInserts(specs[i - 1].kind)) {
            EXPECT_GT(specs[i].first, specs[i - 1].first + specs[i - 1].count) << texts[i];
          }
        }
        const std::vector<std::pair<int, int>> events = PerturbedOutputFrames(specs);
        const std::vector<PlannedFrame> plan = PlanPerturbation(specs, timestamps, 1 / t.fps);
        for (size_t j = 0; j < specs.size(); ++j) {
          int first = -1, last = -1;
          for (size_t k = 0; k < plan.size(); ++k) {
            if (plan[k].spec != static_cast<int>(j)) continue;
            if (first < 0) first = static_cast<int>(k);
            last = static_cast<int>(k);
          }
          EXPECT_EQ(events[j], std::make_pair(first, last)) << texts[j] << " in " << name;
        }
      }
    }
  }
}

TEST(RobustnessMatrix, CombinationsSpreadOutAndASecondInsertionGoesMidSequence) {
  EXPECT_EQ(MatrixSpecs(ParseMatrixKind("standby+blur+object"), 2, kDesk, "desk"),
            (std::vector<std::string>{"standby:0:60:0.3", "blur:221:45:12", "object:442:90:0.6"}));
  EXPECT_EQ(MatrixSpecs(ParseMatrixKind("standby+rotation"), 2, kDesk, "desk"),
            (std::vector<std::string>{"standby:0:60:0.3", "rotation:294:45:15"}));
  // Three in-place kinds at 30%, 45% and 60% of kitti00_200.
  const std::vector<std::string> specs =
      MatrixSpecs(ParseMatrixKind("blur+occlusion+object"), 3, kKitti, "kitti");
  EXPECT_EQ(specs, (std::vector<std::string>{"blur:60:15:24", "occlusion:90:20:1",
                                             "object:120:30:0.8"}));
  // In 100 frames, 45% would be inside the blur (30..44 + a frame's gap) and
  // 60% inside the occlusion: each is pushed past the one before.
  EXPECT_EQ(MatrixSpecs(ParseMatrixKind("blur+occlusion+object"), 3, SequenceTiming{100, 10}, "s"),
            (std::vector<std::string>{"blur:30:15:24", "occlusion:46:20:1", "object:67:30:0.8"}));
  EXPECT_NO_THROW(ValidatePerturbSpecs(Parsed(specs), kKitti.frames));
}

TEST(RobustnessMatrix, ASpecThatDoesNotFitIsAnErrorNamingKindAndSequence) {
  try {
    MatrixSpecs(ParseMatrixKind("object"), 3, SequenceTiming{100, 30}, "short_seq");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "object at strength 3 does not fit into short_seq (100 frames)");
  }
}

TEST(RobustnessMatrix, FrameRateIsTheMedianStep) {
  EXPECT_NEAR(FrameRateOfTimestamps({0, 0.1, 0.2, 0.3, 0.9}), 10, 1e-9);
  EXPECT_EQ(FrameRateOfTimestamps({1.0}), 0);
}

TEST(RobustnessMatrix, KindsWithoutRandomnessRunOneSeedAndNoneOneStrength) {
  const std::vector<MatrixKind> kinds = {ParseMatrixKind("none"), ParseMatrixKind("blur"),
                                         ParseMatrixKind("dark")};
  const std::vector<MatrixCell> cells = MatrixCells({"a", "b"}, kinds, {1, 3}, {4, 5, 6});
  ASSERT_EQ(cells.size(), 2u * (1 + 2 + 2));
  EXPECT_EQ(cells[0].kind, "none");
  EXPECT_EQ(cells[0].strength, 0);
  EXPECT_EQ(cells[0].seeds, std::vector<int>{4});
  EXPECT_EQ(cells[1].kind, "blur");
  EXPECT_EQ(cells[1].strength, 1);
  EXPECT_EQ(cells[2].strength, 3);
  EXPECT_EQ(cells[2].seeds, std::vector<int>{4});  // The first seed alone.
  EXPECT_FALSE(cells[2].uses_seed);
  EXPECT_EQ(cells[3].kind, "dark");
  EXPECT_EQ(cells[3].seeds, (std::vector<int>{4, 5, 6}));
  EXPECT_TRUE(cells[3].uses_seed);
  EXPECT_EQ(cells[5].sequence, "b");
}

TEST(RobustnessMatrix, LostFramesGroupIntoStretchesOfOneReason) {
  const std::vector<LostStretch> s = GroupLostStretches({
      {302, "too_few_matches", true},
      {0, "not_initialized", false},
      {300, "too_few_matches", true},
      {1, "not_initialized", false},
      {301, "too_few_matches", false},
      {303, "tracking_failed", false},
      {310, "too_few_matches", false},
  });
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(LostStretchText(s[0]), "0-1 not_initialized");
  EXPECT_EQ(LostStretchText(s[1]), "300-302 too_few_matches (2 recovered)");
  EXPECT_EQ(LostStretchText(s[2]), "303 tracking_failed");
  EXPECT_EQ(LostStretchText(s[3]), "310 too_few_matches");
  EXPECT_TRUE(GroupLostStretches({}).empty());
}

TEST(RobustnessMatrix, SeedStatsSkipMissingValues) {
  const SeedStats s = AggregateSeeds({0.9, std::nullopt, 0.8, 1.0});
  EXPECT_EQ(s.count, 3);
  EXPECT_EQ(s.missing, 1);
  EXPECT_DOUBLE_EQ(*s.mean, 0.9);
  EXPECT_DOUBLE_EQ(*s.min, 0.8);
  EXPECT_DOUBLE_EQ(*s.max, 1.0);
  const SeedStats none = AggregateSeeds({std::nullopt});
  EXPECT_EQ(none.count, 0);
  EXPECT_FALSE(none.mean.has_value());
}

const MetricRule& Rule(MatrixMetric m) {
  for (const MetricRule& r : MatrixMetricRules()) {
    if (r.metric == m) return r;
  }
  throw std::logic_error("no rule");
}

TEST(RobustnessMatrix, WorseOnlyBeyondTheSeedSpreadOrTheFloor) {
  const MetricRule& tcr = Rule(MatrixMetric::kOnlineTcr);
  const SeedStats base = AggregateSeeds({0.95, 0.93, 0.94});  // Spread 0.02.
  EXPECT_NEAR(NoiseOf(AggregateSeeds({0.92}), base, tcr), 0.02, 1e-12);
  EXPECT_FALSE(WorseBeyondNoise(AggregateSeeds({0.925}), base, tcr));  // 0.015 down.
  EXPECT_TRUE(WorseBeyondNoise(AggregateSeeds({0.90}), base, tcr));    // 0.04 down.
  EXPECT_FALSE(WorseBeyondNoise(AggregateSeeds({0.99}), base, tcr));   // Better.
  // The current build's own spread counts as noise too.
  EXPECT_FALSE(WorseBeyondNoise(AggregateSeeds({0.96, 0.86}), base, tcr));
  // One seed each: the floor of 0.01.
  EXPECT_FALSE(WorseBeyondNoise(AggregateSeeds({0.941}), AggregateSeeds({0.95}), tcr));
  EXPECT_TRUE(WorseBeyondNoise(AggregateSeeds({0.93}), AggregateSeeds({0.95}), tcr));

  // Lower is better for ATE, with a floor of 10% of the baseline's.
  const MetricRule& ate = Rule(MatrixMetric::kAteGlobal);
  EXPECT_FALSE(WorseBeyondNoise(AggregateSeeds({0.109}), AggregateSeeds({0.1}), ate));
  EXPECT_TRUE(WorseBeyondNoise(AggregateSeeds({0.111}), AggregateSeeds({0.1}), ate));
  EXPECT_FALSE(WorseBeyondNoise(AggregateSeeds({0.05}), AggregateSeeds({0.1}), ate));
  // A figure lost (failed run, no alignment) is worse; none to compare is not.
  EXPECT_TRUE(WorseBeyondNoise(AggregateSeeds({std::nullopt}), AggregateSeeds({0.1}), ate));
  EXPECT_TRUE(
      WorseBeyondNoise(AggregateSeeds({0.1, std::nullopt}), AggregateSeeds({0.1, 0.1}), ate));
  EXPECT_FALSE(WorseBeyondNoise(AggregateSeeds({0.5}), AggregateSeeds({std::nullopt}), ate));

  // One more map at the end is worse.
  const MetricRule& maps = Rule(MatrixMetric::kMapsAtEnd);
  EXPECT_TRUE(WorseBeyondNoise(AggregateSeeds({2}), AggregateSeeds({1}), maps));
  EXPECT_FALSE(WorseBeyondNoise(AggregateSeeds({1}), AggregateSeeds({1}), maps));
}

RunFigures Figures(double online, double overall, int64_t maps_at_end, double ate) {
  RunFigures f;
  f.frames = 100;
  f.untracked = static_cast<int64_t>(100 * (1 - online) + 0.5);
  f.online_tcr = online;
  f.overall_tcr = overall;
  f.maps = maps_at_end;
  f.maps_at_end = maps_at_end;
  f.ate_global_rmse_m = ate;
  f.map_ates = {{0, 80, ate}, {1, 3, std::nullopt}};
  f.lost = {{40, 49, "too_few_matches", 5}};
  return f;
}

// A report of one seeded cell (seeds 0 and 1) and one fixed cell, recovery
// on and off, this build and a baseline.
MatrixReport SmallReport() {
  MatrixReport r;
  MatrixCell dark;
  dark.sequence = "desk";
  dark.kind = "dark";
  dark.strength = 2;
  dark.seeds = {0, 1};
  dark.uses_seed = true;
  dark.specs = {"dark:40:10:0.03"};
  dark.events = {{40, 49}};
  MatrixCell blur = dark;
  blur.kind = "blur";
  blur.seeds = {0};
  blur.uses_seed = false;
  blur.specs = {"blur:40:10:12"};
  r.cells = {dark, blur};
  r.recovery = {true, false};
  r.has_baseline = true;
  r.baseline_bin = "/old/tools";
  r.date = "2026-12-24 12:00 UTC";
  r.note = "at abc1234";
  r.command = "slamdb_matrix --data D";
  r.wall_s = 90;
  for (bool baseline : {false, true}) {
    // dark: seeds 0.85/0.95 online with recovery; without, equal builds.
    r.runs.push_back({0, 0, true, baseline, Figures(0.85, 1.0, 1, 0.02)});
    r.runs.push_back({0, 1, true, baseline, Figures(0.95, 1.0, 1, 0.03)});
    r.runs.push_back({0, 0, false, baseline, Figures(0.9, 0.9, 1, 0.02)});
    r.runs.push_back({0, 1, false, baseline, Figures(0.9, 0.9, 1, 0.02)});
    // blur: this build loses 5 points of online TCR without recovery, and
    // its run with recovery failed.
    RunFigures on = Figures(0.9, 1.0, 1, 0.02);
    if (!baseline) {
      on = RunFigures{};
      on.failed = true;
      on.error = "slamdb_run failed (signal 11); see runs/x.log";
      on.log = "runs/x.log";
    }
    r.runs.push_back({1, 0, true, baseline, on});
    r.runs.push_back({1, 0, false, baseline, Figures(baseline ? 0.9 : 0.85, 0.9, 1, 0.02)});
  }
  return r;
}

TEST(RobustnessMatrix, MarkdownShowsMeansSpreadsFailuresAndWorseCells) {
  const std::string md = RenderMatrixMarkdown(SmallReport());
  EXPECT_EQ(md.rfind("Robustness matrix of 2026-12-24 12:00 UTC, at abc1234: 1 sequences, 2 kinds, "
                     "2 cells, 12 runs in 1.5 min.",
                     0),
            0u)
      << md;
  EXPECT_NE(md.find("| sequence | kind | str | specs @ output frames | seeds | online on | "
                    "online off | overall on | overall off | maps made/end on |"),
            std::string::npos)
      << md;
  // dark: the mean of the two seeds and their range; the same without.
  EXPECT_NE(md.find("| desk | dark | 2 | `dark:40:10:0.03` @40-49 | 0,1 | 0.900 (0.850-0.950) | "
                    "0.900 | 1.000 | 0.900 | 1 / 1 | 1 / 1 | 0.0250 (0.0200-0.0300) | 0.0200 | "
                    "0.020, -; 0.030, - | 0.020, -; 0.020, - | 10 (5-15) | 10 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| desk | blur | 2 | `blur:40:10:12` @40-49 | 0 (fixed) | **failed** | 0.850 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("Baseline build (/old/tools):"), std::string::npos) << md;
  EXPECT_NE(md.find("- desk blur 2 seed 0, recovery on: slamdb_run failed (signal 11); see "
                    "runs/x.log\n"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("- desk dark 2 seed 1, recovery off: 40-49 too_few_matches (5 recovered)\n"),
            std::string::npos)
      << md;
  // Worse: blur with recovery (failed) and blur without (0.05 below, beyond
  // the floor); dark's 0.9 against 0.9 is not.
  EXPECT_NE(md.find("- desk blur 2, recovery on: runs failed 1 failed vs baseline 0\n"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("- desk blur 2, recovery off: online TCR 0.850 vs baseline 0.900 (noise "
                    "0.010)\n"),
            std::string::npos)
      << md;
  EXPECT_EQ(md.find("- desk dark 2, recovery"), std::string::npos) << md;
  EXPECT_NE(md.find("\n1 cells worse beyond noise\n"), std::string::npos) << md;
}

TEST(RobustnessMatrix, WithoutBaselineNoComparison) {
  MatrixReport r = SmallReport();
  r.has_baseline = false;
  std::vector<MatrixRun> own;
  for (const MatrixRun& run : r.runs) {
    if (!run.baseline) own.push_back(run);
  }
  r.runs = own;
  EXPECT_TRUE(FindWorseCells(r).empty());
  const std::string md = RenderMatrixMarkdown(r);
  EXPECT_EQ(md.find("Baseline build"), std::string::npos) << md;
  EXPECT_EQ(md.find("worse beyond noise"), std::string::npos) << md;
}

TEST(RobustnessMatrix, JsonHoldsEveryRunsFigures) {
  const MatrixReport report = SmallReport();
  const YamlNode root = ParseYaml(RenderMatrixJson(report), "matrix.json");
  EXPECT_EQ(root.GetString("note"), "at abc1234");
  const YamlNode& cells = root.Get("cells");
  ASSERT_EQ(cells.size(), 2u);
  EXPECT_EQ(cells[0].GetString("kind"), "dark");
  EXPECT_EQ(cells[0].Get("specs")[0].GetString("spec"), "dark:40:10:0.03");
  EXPECT_EQ(cells[0].Get("specs")[0].GetInt("last_output_frame"), 49);
  const YamlNode& runs = cells[0].Get("runs");
  ASSERT_EQ(runs.size(), 8u);
  EXPECT_EQ(runs[1].GetInt("seed"), 1);
  EXPECT_DOUBLE_EQ(runs[1].GetDouble("online_tcr"), 0.95);
  EXPECT_EQ(runs[1].GetString("build"), "this");
  EXPECT_EQ(runs[4].GetString("build"), "baseline");
  EXPECT_EQ(runs[0].Get("map_ate").size(), 2u);
  EXPECT_EQ(runs[0].Get("map_ate")[1].GetString("ate_rmse_m"), "null");
  EXPECT_EQ(runs[0].Get("lost_stretches")[0].GetString("reason"), "too_few_matches");
  EXPECT_TRUE(cells[1].Get("runs")[0].GetBool("failed"));
  EXPECT_EQ(root.Get("worse").size(), 2u);
}

}  // namespace
}  // namespace slamdb
