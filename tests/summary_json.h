// slamdb_run's --summary-json file for the integration tests.
#pragma once

#include <map>
#include <string>

#include "util/output_path.h"
#include "util/yaml.h"

namespace slamdb {

// The --summary-json object (flat: numbers, strings or null) as name ->
// text, read with the YAML reader (JSON's flow mapping is YAML).
inline std::map<std::string, std::string> ReadSummaryJson(const std::string& path) {
  const YamlNode root = ParseYaml(ReadFileToString(path), path);
  std::map<std::string, std::string> out;
  for (size_t i = 0; i < root.size(); ++i) out[root.keys()[i]] = root[i].AsString();
  return out;
}

}  // namespace slamdb
