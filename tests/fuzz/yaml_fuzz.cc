// libFuzzer target: the YAML reader (util/yaml.cc on yaml-cpp: camera files,
// ORB-SLAM3 settings, slamdb's config) and every accessor on what it
// returns. Bad text must throw InputError, never crash or hang. Debian's
// yaml-cpp is not instrumented, so coverage guides through yaml.cc only.
#include <cstddef>
#include <cstdint>
#include <string>

#include "util/check.h"
#include "util/yaml.h"

namespace {

void Walk(const slamdb::YamlNode& node, int depth) {
  if (depth > slamdb::kMaxYamlDepth + 1) __builtin_trap();
  try { node.AsDouble(); } catch (const slamdb::InputError&) {}
  try { node.AsInt(); } catch (const slamdb::InputError&) {}
  try { node.AsBool(); } catch (const slamdb::InputError&) {}
  try { node.AsDoubleVector(); } catch (const slamdb::InputError&) {}
  try { node.AsMatrix(); } catch (const slamdb::InputError&) {}
  for (size_t i = 0; i < node.size(); ++i) Walk(node[i], depth + 1);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    Walk(slamdb::ParseYaml(text, "fuzz.yaml"), 0);
  } catch (const slamdb::InputError&) {
  }
  return 0;
}
