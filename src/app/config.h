// slamdb's parameters: every component's Options, read from YAML
// (config/slamdb.yaml documents every key and holds the defaults).
// Only app/ reads config files into Options structs.
#pragma once

#include <string>

#include "db/database_writer.h"
#include "features/orb_extractor.h"
#include "mapping/local_mapper.h"
#include "recovery/recovery_worker.h"
#include "tracking/tracker.h"

namespace slamdb {

struct SlamdbConfig {
  SlamdbConfig() { tracking.keyframes.max_frames = 0; }  // 0: the frame rate.
  OrbOptions features;
  DatabaseWriterOptions database;
  TrackerOptions tracking;
  LocalMapperOptions mapping;
  RecoveryOptions recovery;
  // tracking.place_recognition: relocalization through the shipped
  // vocabulary's keyframe database (tracking.relocalization.vocabulary);
  // false: exhaustive matching against every map point.
  bool place_recognition = true;
  // mapping.detect_loops: loop detection after each keyframe (events of
  // type loop); mapping.correct_loops corrects them.
  bool detect_loops = true;
};

// config.recovery with what it takes from the other sections (the
// extractor's keypoint budget).
RecoveryOptions RecoveryOptionsOf(const SlamdbConfig& config);

// The defaults, overridden by the keys in `path`. Throws InputError naming
// the file (and line) for unreadable files, unknown keys, bad values and
// values that fail the Options' Check().
SlamdbConfig LoadConfig(const std::string& path);

// Applies the keys of a parsed YAML text onto `config` (same errors).
void ApplyConfigYaml(const std::string& text, const std::string& source,
                     SlamdbConfig* config);

// The configuration a database's run was made with (runs.config_yaml over
// the defaults); the defaults when there is no run row (old or hand-made
// databases). Errors as ApplyConfigYaml's, naming the database.
SlamdbConfig RunConfigOf(const Database& db);

// The effective configuration as YAML, loadable by LoadConfig.
std::string ConfigToYaml(const SlamdbConfig& config);

}  // namespace slamdb
