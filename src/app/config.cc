#include "app/config.h"

#include <cstdio>
#include <sstream>
#include <variant>
#include <vector>

#include "util/check.h"
#include "util/output_path.h"
#include "util/yaml.h"

namespace slamdb {

namespace {

struct Binding {
  const char* section;
  const char* key;
  std::variant<int*, double*, bool*> target;
};

// Every configurable value, by section and key. One table drives reading,
// writing and the check that config/slamdb.yaml lists them all.
std::vector<Binding> Bindings(SlamdbConfig* c) {
  return {
      {"features", "num_features", &c->features.num_features},
      {"features", "num_levels", &c->features.num_levels},
      {"features", "scale_factor", &c->features.scale_factor},
      {"features", "fast_threshold", &c->features.fast_threshold},
      {"features", "min_fast_threshold", &c->features.min_fast_threshold},
      {"features", "edge_threshold", &c->features.edge_threshold},
      {"features", "cell_size", &c->features.cell_size},
      {"database", "max_queue_jobs", &c->database.max_queue_jobs},
      {"database", "batch_frames", &c->database.batch_frames},
      {"database", "batch_ms", &c->database.batch_ms},
      {"database", "point_move_threshold", &c->database.point_move_threshold},
      {"tracking", "min_inliers", &c->tracking.min_inliers},
      {"tracking", "min_inliers_after_relocalization",
       &c->tracking.min_inliers_after_relocalization},
      {"tracking", "predicted_pose_radius_factor",
       &c->tracking.predicted_pose_radius_factor},
      {"tracking", "predicted_pose_min_visible_share",
       &c->tracking.predicted_pose_min_visible_share},
      {"tracking", "min_inliers_from_prediction",
       &c->tracking.min_inliers_from_prediction},
      {"tracking", "min_keyframes_to_keep_map",
       &c->tracking.min_keyframes_to_keep_map},
      {"tracking", "reinit_after_frames", &c->tracking.reinit_after_frames},
      {"tracking", "relocalize_while_initializing",
       &c->tracking.relocalize_while_initializing},
      {"tracking", "place_recognition", &c->place_recognition},
      {"tracking", "relocalization_candidates",
       &c->tracking.relocalization.candidates.max_candidates},
      {"tracking", "relocalization_exhaustive_fallback",
       &c->tracking.relocalization.exhaustive_fallback},
      {"tracking", "initialize_from_frame",
       &c->tracking.initialize_from_frame},
      {"tracking", "keyframe_max_frames", &c->tracking.keyframes.max_frames},
      {"tracking", "keyframe_min_frames", &c->tracking.keyframes.min_frames},
      {"tracking", "frames_follow_keyframes", &c->tracking.frames_follow_keyframes},
      {"tracking", "frames_follow_corrections", &c->tracking.frames_follow_corrections},
      {"tracking", "keyframe_ref_ratio", &c->tracking.keyframes.ref_ratio},
      {"tracking", "keyframe_min_baseline_depth_ratio",
       &c->tracking.keyframes.min_baseline_depth_ratio},
      {"tracking", "keyframe_weak_ratio", &c->tracking.keyframes.weak_ratio},
      {"tracking", "keyframe_min_keypoint_share", &c->tracking.keyframes.min_keypoint_share},
      {"tracking", "keyframe_degraded_max_inliers",
       &c->tracking.keyframes.degraded_max_inliers},
      {"tracking", "keyframe_critical_inliers", &c->tracking.keyframes.critical_inliers},
      {"mapping", "triangulation_neighbors",
       &c->mapping.point_creation.num_neighbors},
      {"mapping", "triangulation_temporal_neighbors",
       &c->mapping.point_creation.num_temporal_neighbors},
      {"mapping", "local_ba_max_keyframes", &c->mapping.local_ba.max_local_keyframes},
      {"mapping", "local_ba_min_fixed_keyframes",
       &c->mapping.local_ba.min_fixed_keyframes},
      {"mapping", "min_point_depth_share", &c->mapping.point_creation.min_depth_share},
      {"mapping", "min_baseline_depth_ratio",
       &c->mapping.point_creation.min_baseline_depth_ratio},
      {"mapping", "cull_keyframes", &c->mapping.cull_keyframes},
      {"mapping", "detect_loops", &c->detect_loops},
      {"mapping", "correct_loops", &c->mapping.correct_loops},
      {"mapping", "loop_correction_min_inliers", &c->mapping.loop_correction.min_inliers},
      {"mapping", "merge_maps", &c->mapping.merge_maps},
      {"mapping", "merge_min_inliers", &c->mapping.map_merge.min_inliers},
      {"mapping", "merge_check", &c->mapping.loop_detection.check_merges},
      {"mapping", "loop_check", &c->mapping.loop_detection.check_loops},
      {"mapping", "merge_check_rounds", &c->mapping.loop_detection.merge_check.refine_rounds},
      {"mapping", "merge_check_min_matches", &c->mapping.loop_detection.merge_check.min_matches},
      {"mapping", "merge_check_confirming_neighbors",
       &c->mapping.loop_detection.merge_check.confirming_neighbors},
      {"mapping", "merge_follow_welding_window",
       &c->mapping.map_merge.follow_welding_window},
      {"mapping", "global_ba", &c->mapping.global_ba},
      {"recovery", "min_inliers", &c->recovery.registration.min_inliers},
      {"recovery", "neighbor_radius_px",
       &c->recovery.registration.neighbor_radius_px},
      {"recovery", "max_consecutive_failures",
       &c->recovery.max_consecutive_failures},
      {"recovery", "insert_keyframes", &c->recovery.insert_keyframes},
      {"recovery", "triangulate_points", &c->recovery.triangulate_points},
      {"recovery", "keyframe_ref_ratio", &c->recovery.keyframe_ref_ratio},
      {"recovery", "keyframe_min_gap", &c->recovery.keyframe_min_gap},
      {"recovery", "keyframe_min_keypoint_share", &c->recovery.keyframe_min_keypoint_share},
      {"recovery", "keyframe_min_baseline_depth_ratio",
       &c->recovery.keyframe_min_baseline_depth_ratio},
  };
}

std::string FormatDouble(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  // Shortest text that reads back exactly.
  for (int precision = 1; precision <= 17; ++precision) {
    char shorter[32];
    std::snprintf(shorter, sizeof(shorter), "%.*g", precision, v);
    if (std::stod(shorter) == v) {
      std::string s = shorter;
      if (s.find_first_of(".eE") == std::string::npos) s += ".0";
      return s;
    }
  }
  return buf;
}

}  // namespace

void ApplyConfigYaml(const std::string& text, const std::string& source,
                     SlamdbConfig* config) {
  const YamlNode root = ParseYaml(text, source);
  if (!root.IsMap()) root.Fail("expected a mapping of sections");
  std::vector<Binding> bindings = Bindings(config);
  for (size_t i = 0; i < root.size(); ++i) {
    const std::string& section = root.keys()[i];
    const YamlNode& node = root[i];
    bool known_section = false;
    for (const Binding& b : bindings) known_section |= section == b.section;
    if (!known_section) {
      node.Fail("unknown section '" + section +
                "' (see config/slamdb.yaml for the keys)");
    }
    if (!node.IsMap()) node.Fail("expected a mapping of keys");
    for (size_t j = 0; j < node.size(); ++j) {
      const std::string& key = node.keys()[j];
      const YamlNode& value = node[j];
      const Binding* binding = nullptr;
      for (const Binding& b : bindings) {
        if (section == b.section && key == b.key) binding = &b;
      }
      if (!binding) {
        value.Fail("unknown key '" + key + "' in section '" + section +
                   "' (see config/slamdb.yaml)");
      }
      std::visit(
          [&](auto* target) {
            using T = std::remove_pointer_t<decltype(target)>;
            if constexpr (std::is_same_v<T, int>) {
              *target = value.AsInt();
            } else if constexpr (std::is_same_v<T, double>) {
              *target = value.AsDouble();
            } else {
              *target = value.AsBool();
            }
          },
          binding->target);
    }
  }
  if (!config->features.Check()) {
    throw InputError(
        source +
        ": features: invalid values (need num_features > 0, "
        "num_levels >= 1, scale_factor > 1, 0 < min_fast_threshold "
        "<= fast_threshold <= 255, edge_threshold >= 19, cell_size >= 8)");
  }
  if (!config->tracking.Check()) {
    throw InputError(source + ": tracking: invalid values (counts must be "
                              "positive, keyframe_ref_ratio in (0, 1], "
                              "predicted_pose_radius_factor 0 or >= 1, "
                              "min_inliers_from_prediction <= min_inliers, "
                              "predicted_pose_min_visible_share in [0, 1])");
  }
  if (!config->mapping.Check()) {
    throw InputError(source + ": mapping: invalid values (counts must be "
                              "non-negative)");
  }
  if (!config->recovery.Check()) {
    throw InputError(source + ": recovery: invalid values (counts and "
                              "neighbor_radius_px must be positive)");
  }
  if (!config->database.Check()) {
    throw InputError(source +
                     ": database: invalid values (max_queue_jobs, batch_frames "
                     "and batch_ms must be positive, point_move_threshold not negative)");
  }
}

RecoveryOptions RecoveryOptionsOf(const SlamdbConfig& config) {
  RecoveryOptions options = config.recovery;
  options.expected_keypoints = config.features.num_features;
  return options;
}

SlamdbConfig LoadConfig(const std::string& path) {
  SlamdbConfig config;
  ApplyConfigYaml(ReadFileToString(path), path, &config);
  return config;
}

SlamdbConfig RunConfigOf(const Database& db) {
  SlamdbConfig config;
  if (const std::optional<RunInfo> run = db.ReadRun()) {
    ApplyConfigYaml(run->config_yaml, db.path() + " (runs.config_yaml)", &config);
  }
  return config;
}

std::string ConfigToYaml(const SlamdbConfig& config) {
  SlamdbConfig copy = config;
  std::ostringstream out;
  std::string section;
  for (const Binding& b : Bindings(&copy)) {
    if (section != b.section) {
      section = b.section;
      out << section << ":\n";
    }
    out << "  " << b.key << ": ";
    std::visit(
        [&](auto* target) {
          using T = std::remove_pointer_t<decltype(target)>;
          if constexpr (std::is_same_v<T, double>) {
            out << FormatDouble(*target);
          } else if constexpr (std::is_same_v<T, bool>) {
            out << (*target ? "true" : "false");
          } else {
            out << *target;
          }
        },
        b.target);
    out << "\n";
  }
  return out.str();
}

}  // namespace slamdb
