#include "app/robustness_matrix.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "util/check.h"
#include "util/json.h"
#include "util/string_util.h"

namespace slamdb {

namespace {

// Every perturbation kind, in slamdb_perturb's order.
constexpr PerturbKind kAllKinds[] = {PerturbKind::kStandby,  PerturbKind::kRotation,
                                     PerturbKind::kBlur,     PerturbKind::kDark,
                                     PerturbKind::kNoise,    PerturbKind::kOcclusion,
                                     PerturbKind::kObject};

// seconds and parameter for strengths 1, 2, 3.
struct KindStrengths {
  PerturbKind kind;
  MatrixStrength levels[3];
};

// Strength 2 is tools/recovery_bench.sh's spec of the kind (at 30 fps), but
// for the object, whose 0.6 is strength 2 and moving_object_bench.sh's 0.35
// on kitti00_200 strength 1.
constexpr KindStrengths kStrengths[] = {
    {PerturbKind::kStandby, {{1, 0.3}, {2, 0.3}, {4, 0.3}}},
    {PerturbKind::kRotation, {{1, 8}, {1.5, 15}, {2, 30}}},
    {PerturbKind::kBlur, {{1.5, 6}, {1.5, 12}, {1.5, 24}}},
    {PerturbKind::kDark, {{1.5, 0.08}, {1.5, 0.03}, {1.5, 0.01}}},
    {PerturbKind::kNoise, {{1.5, 20}, {1.5, 40}, {1.5, 80}}},
    {PerturbKind::kOcclusion, {{2, 0.8}, {2, 0.97}, {2, 1.0}}},
    {PerturbKind::kObject, {{3, 0.35}, {3, 0.6}, {3, 0.8}}},
};

std::string FormatNumber(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string Format(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

bool KindUsesRng(PerturbKind k) {
  return k == PerturbKind::kStandby || k == PerturbKind::kDark || k == PerturbKind::kNoise ||
         k == PerturbKind::kObject;
}

}  // namespace

MatrixKind ParseMatrixKind(const std::string& name) {
  MatrixKind kind;
  kind.name = name;
  if (name == "none") return kind;
  for (const std::string& part : SplitFields(name, "+")) {
    std::optional<PerturbKind> found;
    for (PerturbKind k : kAllKinds) {
      if (part == PerturbKindName(k)) found = k;
    }
    if (!found) {
      throw InputError("unknown kind '" + part + "' in '" + name +
                       "' (none, or standby, rotation, blur, dark, noise, occlusion, object "
                       "joined by '+')");
    }
    if (std::find(kind.parts.begin(), kind.parts.end(), *found) != kind.parts.end()) {
      throw InputError("kind '" + name + "' names '" + part + "' twice");
    }
    kind.parts.push_back(*found);
  }
  if (kind.parts.empty()) throw InputError("empty kind '" + name + "'");
  return kind;
}

std::vector<std::string> DefaultMatrixKinds() {
  return {"none",      "standby", "rotation",   "blur",         "dark",
          "noise",     "occlusion", "object",   "blur+object",  "dark+occlusion",
          "standby+blur+object"};
}

bool MatrixKindUsesSeed(const MatrixKind& kind) {
  return std::any_of(kind.parts.begin(), kind.parts.end(), KindUsesRng);
}

MatrixStrength MatrixStrengthOf(PerturbKind kind, int strength) {
  THROW_CHECK_GE(strength, kMinMatrixStrength);
  THROW_CHECK_LE(strength, kMaxMatrixStrength);
  for (const KindStrengths& k : kStrengths) {
    if (k.kind == kind) return k.levels[strength - 1];
  }
  THROW_CHECK_MSG(false, "no strengths for kind " << PerturbKindName(kind));
  return {};
}

std::string MatrixStrengthTable() {
  std::string out = "| kind | parameter | 1 (mild) | 2 (medium) | 3 (strong) | seeded |\n"
                    "|---|---|---|---|---|---|\n";
  for (const KindStrengths& k : kStrengths) {
    out += std::string("| ") + PerturbKindName(k.kind) + " | " + PerturbParamName(k.kind);
    for (const MatrixStrength& s : k.levels) {
      out += " | " + FormatNumber(s.param) + ", " + FormatNumber(s.seconds) + " s";
    }
    out += std::string(" | ") + (KindUsesRng(k.kind) ? "yes" : "no") + " |\n";
  }
  return out;
}

double FrameRateOfTimestamps(const std::vector<double>& timestamps) {
  std::vector<double> steps;
  for (size_t i = 1; i < timestamps.size(); ++i) {
    const double d = timestamps[i] - timestamps[i - 1];
    if (d > 0) steps.push_back(d);
  }
  if (steps.empty()) return 0;
  std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
  return 1.0 / steps[steps.size() / 2];
}

std::vector<std::string> MatrixSpecs(const MatrixKind& kind, int strength,
                                     const SequenceTiming& timing,
                                     const std::string& sequence_name) {
  THROW_CHECK_GT(timing.frames, 0);
  THROW_CHECK_GT(timing.fps, 0);
  const auto count_of = [&](const MatrixStrength& s) {
    return std::max(1, static_cast<int>(std::lround(s.seconds * timing.fps)));
  };
  const auto spec = [](PerturbKind k, int first, int count, double param) {
    return std::string(PerturbKindName(k)) + ":" + std::to_string(first) + ":" +
           std::to_string(count) + ":" + FormatNumber(param);
  };
  std::vector<std::string> specs;
  std::vector<PerturbKind> later;
  bool inserted_at_start = false;
  for (PerturbKind k : kind.parts) {
    if (PerturbKindInserts(k) && !inserted_at_start) {
      const MatrixStrength s = MatrixStrengthOf(k, strength);
      specs.push_back(spec(k, 0, count_of(s), s.param));
      inserted_at_start = true;
    } else {
      later.push_back(k);
    }
  }
  const int n = timing.frames;
  int earliest = 0;
  for (size_t i = 0; i < later.size(); ++i) {
    const double at = later.size() == 1 ? 0.4 : 0.3 + 0.3 * static_cast<double>(i) /
                                                         static_cast<double>(later.size() - 1);
    const int first = std::max(static_cast<int>(std::lround(at * n)), earliest);
    const MatrixStrength s = MatrixStrengthOf(later[i], strength);
    const int count = count_of(s);
    // An insertion takes frame `first` alone; a range all of its frames.
    const int last = PerturbKindInserts(later[i]) ? first : first + count - 1;
    if (last >= n) {
      throw InputError(kind.name + " at strength " + std::to_string(strength) +
                       " does not fit into " + sequence_name + " (" + std::to_string(n) +
                       " frames)");
    }
    specs.push_back(spec(later[i], first, count, s.param));
    earliest = last + 2;  // One untouched frame between two.
  }
  return specs;
}

std::vector<std::pair<int, int>> PerturbedOutputFrames(const std::vector<PerturbSpec>& specs) {
  std::vector<std::pair<int, int>> out;
  for (const PerturbSpec& s : specs) {
    // Frames inserted before this one's first output frame: an insertion is
    // preceded by the insertions at earlier frames, a range also by one at
    // its own first frame.
    int shift = 0;
    for (const PerturbSpec& o : specs) {
      if (!PerturbKindInserts(o.kind) || &o == &s) continue;
      if (o.first < s.first || (o.first == s.first && !PerturbKindInserts(s.kind))) {
        shift += o.count;
      }
    }
    out.emplace_back(s.first + shift, s.first + shift + s.count - 1);
  }
  return out;
}

std::vector<MatrixCell> MatrixCells(const std::vector<std::string>& sequences,
                                    const std::vector<MatrixKind>& kinds,
                                    const std::vector<int>& strengths,
                                    const std::vector<int>& seeds) {
  THROW_CHECK(!seeds.empty());
  std::vector<MatrixCell> cells;
  for (const std::string& seq : sequences) {
    for (const MatrixKind& kind : kinds) {
      MatrixCell cell;
      cell.sequence = seq;
      cell.kind = kind.name;
      cell.uses_seed = MatrixKindUsesSeed(kind);
      cell.seeds = cell.uses_seed ? seeds : std::vector<int>{seeds.front()};
      if (kind.parts.empty()) {
        cells.push_back(cell);  // Strength 0.
        continue;
      }
      for (int s : strengths) {
        THROW_CHECK_GE(s, kMinMatrixStrength);
        THROW_CHECK_LE(s, kMaxMatrixStrength);
        cell.strength = s;
        cells.push_back(cell);
      }
    }
  }
  return cells;
}

std::vector<LostStretch> GroupLostStretches(std::vector<LostFrame> frames) {
  std::sort(frames.begin(), frames.end(),
            [](const LostFrame& a, const LostFrame& b) { return a.frame_id < b.frame_id; });
  std::vector<LostStretch> out;
  for (const LostFrame& f : frames) {
    if (out.empty() || out.back().last + 1 != f.frame_id || out.back().reason != f.reason) {
      out.push_back({f.frame_id, f.frame_id, f.reason, 0});
    }
    out.back().last = f.frame_id;
    out.back().recovered += f.recovered;
  }
  return out;
}

std::string LostStretchText(const LostStretch& s) {
  std::string text = std::to_string(s.first);
  if (s.last != s.first) text += "-" + std::to_string(s.last);
  text += " " + s.reason;
  if (s.recovered > 0) text += " (" + std::to_string(s.recovered) + " recovered)";
  return text;
}

SeedStats AggregateSeeds(const std::vector<std::optional<double>>& values) {
  SeedStats s;
  double sum = 0;
  for (const std::optional<double>& v : values) {
    if (!v || !std::isfinite(*v)) {
      ++s.missing;
      continue;
    }
    ++s.count;
    sum += *v;
    s.min = s.min ? std::min(*s.min, *v) : *v;
    s.max = s.max ? std::max(*s.max, *v) : *v;
  }
  if (s.count > 0) s.mean = sum / s.count;
  return s;
}

const std::vector<MetricRule>& MatrixMetricRules() {
  static const std::vector<MetricRule> kRules = {
      {MatrixMetric::kOnlineTcr, "online TCR", true, 0.01, 0},
      {MatrixMetric::kOverallTcr, "overall TCR", true, 0.01, 0},
      {MatrixMetric::kMapsAtEnd, "maps at the end", false, 0.5, 0},
      {MatrixMetric::kAteGlobal, "ATE global", false, 0.002, 0.1},
  };
  return kRules;
}

double NoiseOf(const SeedStats& current, const SeedStats& baseline, const MetricRule& rule) {
  const auto spread = [](const SeedStats& s) {
    return s.min && s.max ? *s.max - *s.min : 0.0;
  };
  double noise = std::max({spread(current), spread(baseline), rule.floor_abs});
  if (baseline.mean) noise = std::max(noise, rule.floor_rel * std::abs(*baseline.mean));
  return noise;
}

bool WorseBeyondNoise(const SeedStats& current, const SeedStats& baseline, const MetricRule& rule) {
  if (!baseline.mean) return false;
  if (current.missing > baseline.missing || !current.mean) return true;
  const double diff = rule.higher_is_better ? *baseline.mean - *current.mean
                                            : *current.mean - *baseline.mean;
  return diff > NoiseOf(current, baseline, rule);
}

namespace {

std::optional<double> MetricOf(const RunFigures& f, MatrixMetric m) {
  if (f.failed) return std::nullopt;
  switch (m) {
    case MatrixMetric::kOnlineTcr: return f.online_tcr;
    case MatrixMetric::kOverallTcr: return f.overall_tcr;
    case MatrixMetric::kMapsAtEnd: return static_cast<double>(f.maps_at_end);
    case MatrixMetric::kAteGlobal: return f.ate_global_rmse_m;
  }
  return std::nullopt;
}

// The runs of one cell, recovery setting and build, by seed.
std::vector<const MatrixRun*> RunsOf(const MatrixReport& r, size_t cell, bool recovery,
                                     bool baseline) {
  std::vector<const MatrixRun*> out;
  for (const MatrixRun& run : r.runs) {
    if (run.cell == cell && run.recovery == recovery && run.baseline == baseline) {
      out.push_back(&run);
    }
  }
  std::sort(out.begin(), out.end(),
            [](const MatrixRun* a, const MatrixRun* b) { return a->seed < b->seed; });
  return out;
}

template <typename F>
SeedStats StatsOf(const std::vector<const MatrixRun*>& runs, F figure) {
  std::vector<std::optional<double>> v;
  for (const MatrixRun* r : runs) {
    v.push_back(r->figures.failed ? std::nullopt : figure(r->figures));
  }
  return AggregateSeeds(v);
}

int FailedCount(const std::vector<const MatrixRun*>& runs) {
  int n = 0;
  for (const MatrixRun* r : runs) n += r->figures.failed;
  return n;
}

// "0.912", "0.912 (0.900-0.930)" over several seeds, "n/a", "failed".
std::string StatText(const SeedStats& s, const char* format, int failed) {
  if (s.count == 0) return failed > 0 ? "**failed**" : "n/a";
  std::string text = Format(format, *s.mean);
  if (s.count > 1 && *s.max > *s.min) {
    text += " (" + Format(format, *s.min) + "-" + Format(format, *s.max) + ")";
  }
  if (failed > 0) text += " +" + std::to_string(failed) + " **failed**";
  const int null = s.missing - failed;
  if (null > 0) text += " +" + std::to_string(null) + " n/a";
  return text;
}

std::string StrengthText(int strength) {
  return strength == 0 ? "-" : std::to_string(strength);
}

std::string CellName(const MatrixCell& c) {
  return c.sequence + " " + c.kind + (c.strength > 0 ? " " + std::to_string(c.strength) : "");
}

std::string SeedsText(const MatrixCell& c) {
  std::string text;
  for (int s : c.seeds) text += (text.empty() ? "" : ",") + std::to_string(s);
  if (!c.uses_seed) text += " (fixed)";
  return text;
}

std::string SpecsText(const MatrixCell& c) {
  if (c.specs.empty()) return "-";
  std::string text;
  for (size_t i = 0; i < c.specs.size(); ++i) {
    if (i > 0) text += " ";
    text += "`" + c.specs[i] + "`";
    if (i < c.events.size()) {
      text += " @" + std::to_string(c.events[i].first) + "-" + std::to_string(c.events[i].second);
    }
  }
  return text;
}

// Each seed's maps' ATE: "0.012, 0.034; 0.011" ("-" unaligned).
std::string MapAteText(const std::vector<const MatrixRun*>& runs) {
  constexpr size_t kMaxMaps = 4;
  std::string text;
  for (const MatrixRun* r : runs) {
    if (!text.empty()) text += "; ";
    if (r->figures.failed) {
      text += "failed";
      continue;
    }
    const std::vector<MapAte>& maps = r->figures.map_ates;
    if (maps.empty()) text += "-";
    for (size_t i = 0; i < maps.size() && i < kMaxMaps; ++i) {
      if (i > 0) text += ", ";
      text += maps[i].ate_rmse_m ? Format("%.3f", *maps[i].ate_rmse_m) : "-";
    }
    if (maps.size() > kMaxMaps) text += " +" + std::to_string(maps.size() - kMaxMaps);
  }
  return text;
}

std::string OnOff(bool recovery) { return recovery ? "on" : "off"; }

std::string Table(const MatrixReport& r, bool baseline) {
  struct Column {
    std::string title;
    std::string (*text)(const std::vector<const MatrixRun*>&);
  };
  static const Column kColumns[] = {
      {"online",
       [](const std::vector<const MatrixRun*>& runs) {
         return StatText(StatsOf(runs, [](const RunFigures& f) { return f.online_tcr; }), "%.3f",
                         FailedCount(runs));
       }},
      {"overall",
       [](const std::vector<const MatrixRun*>& runs) {
         return StatText(StatsOf(runs, [](const RunFigures& f) { return f.overall_tcr; }), "%.3f",
                         FailedCount(runs));
       }},
      {"maps made/end",
       [](const std::vector<const MatrixRun*>& runs) {
         const int failed = FailedCount(runs);
         return StatText(StatsOf(runs,
                                 [](const RunFigures& f) {
                                   return std::optional<double>(static_cast<double>(f.maps));
                                 }),
                         "%.3g", failed) +
                " / " +
                StatText(StatsOf(runs,
                                 [](const RunFigures& f) {
                                   return std::optional<double>(
                                       static_cast<double>(f.maps_at_end));
                                 }),
                         "%.3g", failed);
       }},
      {"ATE global m",
       [](const std::vector<const MatrixRun*>& runs) {
         return StatText(StatsOf(runs, [](const RunFigures& f) { return f.ate_global_rmse_m; }),
                         "%.4f", FailedCount(runs));
       }},
      {"ATE per map m", [](const std::vector<const MatrixRun*>& runs) { return MapAteText(runs); }},
      {"lost",
       [](const std::vector<const MatrixRun*>& runs) {
         return StatText(StatsOf(runs,
                                 [](const RunFigures& f) {
                                   return std::optional<double>(static_cast<double>(f.untracked));
                                 }),
                         "%.4g", FailedCount(runs));
       }},
  };
  std::string out = "| sequence | kind | str | specs @ output frames | seeds |";
  std::string rule = "|---|---|---|---|---|";
  for (const Column& c : kColumns) {
    for (bool rec : r.recovery) {
      out += " " + c.title + " " + OnOff(rec) + " |";
      rule += "---|";
    }
  }
  out += "\n" + rule + "\n";
  for (size_t i = 0; i < r.cells.size(); ++i) {
    const MatrixCell& c = r.cells[i];
    out += "| " + c.sequence + " | " + c.kind + " | " + StrengthText(c.strength) + " | " +
           SpecsText(c) + " | " + SeedsText(c) + " |";
    for (const Column& col : kColumns) {
      for (bool rec : r.recovery) out += " " + col.text(RunsOf(r, i, rec, baseline)) + " |";
    }
    out += "\n";
  }
  return out;
}

std::string RunName(const MatrixReport& r, const MatrixRun& run) {
  return CellName(r.cells[run.cell]) + " seed " + std::to_string(run.seed) + ", recovery " +
         OnOff(run.recovery) + (run.baseline ? ", baseline" : "");
}

// The number of distinct cells in `worse`.
size_t WorseCellCount(const std::vector<WorseCell>& worse) {
  std::set<size_t> cells;
  for (const WorseCell& w : worse) cells.insert(w.cell);
  return cells.size();
}

}  // namespace

std::vector<WorseCell> FindWorseCells(const MatrixReport& report) {
  std::vector<WorseCell> out;
  if (!report.has_baseline) return out;
  for (size_t i = 0; i < report.cells.size(); ++i) {
    for (bool rec : report.recovery) {
      const std::vector<const MatrixRun*> now = RunsOf(report, i, rec, false);
      const std::vector<const MatrixRun*> base = RunsOf(report, i, rec, true);
      const int failed_now = FailedCount(now), failed_base = FailedCount(base);
      if (failed_now > failed_base) {
        out.push_back({i, rec, "runs failed",
                       std::to_string(failed_now) + " failed vs baseline " +
                           std::to_string(failed_base)});
        continue;
      }
      for (const MetricRule& rule : MatrixMetricRules()) {
        const auto figure = [&rule](const RunFigures& f) { return MetricOf(f, rule.metric); };
        const SeedStats a = StatsOf(now, figure), b = StatsOf(base, figure);
        if (!WorseBeyondNoise(a, b, rule)) continue;
        const std::string fmt = rule.metric == MatrixMetric::kAteGlobal ? "%.4f" : "%.3f";
        out.push_back({i, rec, rule.name,
                       (a.mean ? Format(fmt.c_str(), *a.mean) : std::string("n/a")) +
                           " vs baseline " + Format(fmt.c_str(), *b.mean) + " (noise " +
                           Format(fmt.c_str(), NoiseOf(a, b, rule)) + ")"});
      }
    }
  }
  return out;
}

std::string RenderMatrixMarkdown(const MatrixReport& r) {
  std::set<std::string> sequences;
  std::set<std::string> kinds;
  for (const MatrixCell& c : r.cells) {
    sequences.insert(c.sequence);
    kinds.insert(c.kind);
  }
  std::string out = "Robustness matrix of " + r.date + (r.note.empty() ? "" : ", " + r.note) +
                    ": " + std::to_string(sequences.size()) + " sequences, " +
                    std::to_string(kinds.size()) + " kinds, " + std::to_string(r.cells.size()) +
                    " cells, " + std::to_string(r.runs.size()) + " runs in " +
                    Format("%.1f", r.wall_s / 60) + " min.\n\n";
  if (!r.command.empty()) out += "`" + r.command + "`\n\n";
  out +=
      "Each figure is the mean over the seeds run, with (min-max) over them when they differ: "
      "the run-to-run noise. Kinds that draw no random numbers run one seed (\"fixed\"). "
      "specs: slamdb_perturb's, @ the frames they perturb or insert in the perturbed "
      "sequence. maps: made / left at the end. ATE global: all maps under one Sim(3); ATE per "
      "map: each map under its own, per seed (\";\"), \"-\" not aligned. lost: frames not "
      "tracked online (recovered later or not).\n\n";
  out += Table(r, false);
  std::vector<WorseCell> worse;
  if (r.has_baseline) {
    out += "\nBaseline build (" + r.baseline_bin + "):\n\n" + Table(r, true);
    worse = FindWorseCells(r);
    if (!worse.empty()) {
      out += "\nWorse than the baseline beyond noise:\n\n";
      for (const WorseCell& w : worse) {
        out += "- " + CellName(r.cells[w.cell]) + ", recovery " + OnOff(w.recovery) + ": " +
               w.metric + " " + w.detail + "\n";
      }
    }
  }
  std::string failed;
  for (const MatrixRun& run : r.runs) {
    if (run.figures.failed) failed += "- " + RunName(r, run) + ": " + run.figures.error + "\n";
  }
  if (!failed.empty()) out += "\nFailed runs:\n\n" + failed;
  out += "\nLost stretches (output frame ids, the tracker's reason):\n\n";
  for (const MatrixRun& run : r.runs) {
    if (run.figures.failed) continue;
    std::string line;
    for (const LostStretch& s : run.figures.lost) {
      line += (line.empty() ? "" : "; ") + LostStretchText(s);
    }
    out += "- " + RunName(r, run) + ": " + (line.empty() ? "none" : line) + "\n";
  }
  if (r.has_baseline) {
    out += "\n" + std::to_string(WorseCellCount(worse)) + " cells worse beyond noise\n";
  }
  return out;
}

std::string RenderMatrixJson(const MatrixReport& r) {
  JsonWriter w;
  w.BeginObject()
      .Field("date", r.date)
      .Field("note", r.note)
      .Field("command", r.command)
      .Field("wall_s", r.wall_s)
      .Field("baseline_bin", r.has_baseline ? std::optional<std::string>(r.baseline_bin)
                                            : std::nullopt);
  w.Key("cells").BeginArray();
  for (size_t i = 0; i < r.cells.size(); ++i) {
    const MatrixCell& c = r.cells[i];
    w.BeginObject()
        .Field("sequence", c.sequence)
        .Field("kind", c.kind)
        .Field("strength", c.strength)
        .Field("uses_seed", c.uses_seed);
    w.Key("seeds").BeginArray();
    for (int s : c.seeds) w.Value(s);
    w.EndArray();
    w.Key("specs").BeginArray();
    for (size_t j = 0; j < c.specs.size(); ++j) {
      w.BeginObject().Field("spec", c.specs[j]);
      if (j < c.events.size()) {
        w.Field("first_output_frame", c.events[j].first)
            .Field("last_output_frame", c.events[j].second);
      }
      w.EndObject();
    }
    w.EndArray();
    w.Key("runs").BeginArray();
    for (const MatrixRun& run : r.runs) {
      if (run.cell != i) continue;
      const RunFigures& f = run.figures;
      w.BeginObject()
          .Field("seed", run.seed)
          .Field("recovery", run.recovery)
          .Field("build", run.baseline ? "baseline" : "this")
          .Field("failed", f.failed)
          .Field("error", f.error)
          .Field("log", f.log)
          .Field("db", f.db)
          .Field("summary_json", f.summary_json)
          .Field("frames", f.frames)
          .Field("untracked", f.untracked)
          .Field("recovered", f.recovered)
          .Field("online_tcr", f.online_tcr)
          .Field("overall_tcr", f.overall_tcr)
          .Field("maps", f.maps)
          .Field("maps_at_end", f.maps_at_end)
          .Field("ate_rmse_m", f.ate_rmse_m)
          .Field("ate_global_rmse_m", f.ate_global_rmse_m)
          .Field("window_scale_ratio", f.window_scale_ratio)
          .Field("wall_s", f.wall_s);
      w.Key("map_ate").BeginArray();
      for (const MapAte& m : f.map_ates) {
        w.BeginObject()
            .Field("map_id", m.map_id)
            .Field("poses", m.poses)
            .Field("ate_rmse_m", m.ate_rmse_m)
            .EndObject();
      }
      w.EndArray();
      w.Key("lost_stretches").BeginArray();
      for (const LostStretch& s : f.lost) {
        w.BeginObject()
            .Field("first", s.first)
            .Field("last", s.last)
            .Field("reason", s.reason)
            .Field("recovered", s.recovered)
            .EndObject();
      }
      w.EndArray();
      w.EndObject();
    }
    w.EndArray();
    w.EndObject();
  }
  w.EndArray();
  w.Key("worse").BeginArray();
  for (const WorseCell& wc : FindWorseCells(r)) {
    const MatrixCell& c = r.cells[wc.cell];
    w.BeginObject()
        .Field("sequence", c.sequence)
        .Field("kind", c.kind)
        .Field("strength", c.strength)
        .Field("recovery", wc.recovery)
        .Field("metric", wc.metric)
        .Field("detail", wc.detail)
        .EndObject();
  }
  w.EndArray();
  w.EndObject();
  return w.str() + "\n";
}

}  // namespace slamdb
