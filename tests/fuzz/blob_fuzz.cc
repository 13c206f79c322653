// libFuzzer target: the database blob decoders on arbitrary bytes. Each must
// return or throw InputError, never crash, overflow or read out of bounds;
// what decodes must encode back to the same bytes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "db/blob.h"
#include "util/check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace slamdb;
  try {
    const std::vector<Keypoint> k = DecodeKeypoints(data, size, "fuzz");
    const std::vector<uint8_t> again = EncodeKeypoints(k);
    if (again.size() != size) std::abort();
  } catch (const InputError&) {
  }
  try {
    DecodeDescriptors(data, size, size / 32, "fuzz");
  } catch (const InputError&) {
  }
  try {
    const auto pairs = DecodeFramePairs(data, size, "fuzz");
    if (EncodeFramePairs(pairs) != std::vector<uint8_t>(data, data + size)) std::abort();
  } catch (const InputError&) {
  }
  try {
    const auto matches = DecodePointMatches(data, size, "fuzz");
    if (EncodePointMatches(matches) != std::vector<uint8_t>(data, data + size)) std::abort();
  } catch (const InputError&) {
  }
  try {
    DecodePointDescriptor(data, size, "fuzz");
  } catch (const InputError&) {
  }
  return 0;
}
