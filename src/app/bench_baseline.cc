#include "app/bench_baseline.h"

#include <unistd.h>

#include <filesystem>
#include <vector>

#include "util/check.h"
#include "util/output_path.h"
#include "util/subprocess.h"
#include "util/yaml.h"

namespace slamdb {

namespace {

// A number of the summary JSON; nullopt when the key is missing or null.
std::optional<double> Number(const YamlNode& root, const char* key) {
  const YamlNode* n = root.Find(key);
  if (n == nullptr || !n->IsScalar() || n->AsString() == "null") return std::nullopt;
  return n->AsDouble();
}

}  // namespace

std::optional<double> OptionalRatio(std::optional<double> num, std::optional<double> den) {
  if (!num || !den || !(*den > 0)) return std::nullopt;
  return *num / *den;
}

BenchCost CostOfSummary(const RunSummary& s) {
  BenchCost c;
  c.frames = s.frames;
  c.online_tcr = s.online_tcr;
  c.overall_tcr = s.overall_tcr;
  c.ate_m = s.ate_rmse_m;
  if (s.consistency) c.window_scale_ratio = s.consistency->scale_ratio;
  c.mean_track_ms = s.mean_track_ms;
  c.p95_track_ms = s.p95_track_ms;
  const StageTimes& t = s.stages;
  if (t.frames > 0) {
    c.extract_ms = t.extract_ms / static_cast<double>(t.frames);
    c.db_write_ms = t.db_write_ms / static_cast<double>(t.frames);
  }
  c.db_write_share = OptionalRatio(c.db_write_ms, c.mean_track_ms);
  if (s.write_bytes && s.frames > 0) {
    c.write_kb_per_frame = static_cast<double>(*s.write_bytes) / 1e3 / static_cast<double>(s.frames);
  }
  if (s.peak_rss_bytes) c.peak_rss_mb = static_cast<double>(*s.peak_rss_bytes) / 1e6;
  return c;
}

BenchCost ReadSummaryJsonCost(const std::string& path) {
  const YamlNode root = ParseYaml(ReadFileToString(path), path);  // JSON is YAML.
  const std::optional<double> frames = Number(root, "frames");
  if (!frames) throw InputError(path + ": no \"frames\" in the summary");
  BenchCost c;
  c.frames = static_cast<int64_t>(*frames);
  c.online_tcr = Number(root, "online_tcr");
  c.overall_tcr = Number(root, "overall_tcr");
  c.ate_m = Number(root, "ate_rmse_m");
  c.window_scale_ratio = Number(root, "window_scale_ratio");
  c.mean_track_ms = Number(root, "mean_track_ms");
  c.p95_track_ms = Number(root, "p95_track_ms");
  // The stage_* fields are already per frame.
  c.extract_ms = Number(root, "stage_extract_ms");
  c.db_write_ms = Number(root, "stage_db_write_ms");
  c.db_write_share = OptionalRatio(c.db_write_ms, c.mean_track_ms);
  if (auto w = Number(root, "write_bytes_per_frame")) c.write_kb_per_frame = *w / 1e3;
  if (auto rss = Number(root, "peak_rss_bytes")) c.peak_rss_mb = *rss / 1e6;
  return c;
}

std::string BaselineProgram(const std::string& bin_dir) {
  const std::string program = bin_dir + "/slamdb_run";
  if (::access(program.c_str(), X_OK) != 0) {
    throw InputError(bin_dir + ": no executable slamdb_run in the folder (--baseline-bin)");
  }
  return program;
}

BenchCost RunBaseline(const BaselineRunSpec& spec) {
  const std::string db = spec.out_prefix + ".db";
  const std::string json = spec.out_prefix + ".json";
  const std::string log = spec.out_prefix + ".log";
  for (const std::string& p : {db, db + "-wal", db + "-shm", json, log}) {
    std::error_code ec;
    std::filesystem::remove(p, ec);
  }
  std::vector<std::string> words = {BaselineProgram(spec.bin_dir), "--dataset", spec.dataset_dir,
                                    "--db", db, "--summary-json", json};
  if (!spec.groundtruth.empty()) words.insert(words.end(), {"--gt", spec.groundtruth});
  if (!spec.config_path.empty()) words.insert(words.end(), {"--config", spec.config_path});
  if (spec.max_frames > 0) words.insert(words.end(), {"--max-frames", std::to_string(spec.max_frames)});
  if (spec.mode == "sequential") words.push_back("--sequential");
  if (spec.mode == "realtime") words.push_back("--realtime");
  if (!spec.recovery) words.push_back("--no-recovery");
  RunLoggedCommand(words, log, "baseline slamdb_run");
  return ReadSummaryJsonCost(json);
}

}  // namespace slamdb
