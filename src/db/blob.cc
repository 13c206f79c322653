#include "db/blob.h"

#include <cmath>
#include <cstring>

#include "db/byte_order.h"
#include "util/check.h"

namespace slamdb {
namespace {

using db_internal::GetF32;
using db_internal::GetU32;
using db_internal::GetU64;
using db_internal::PutF32;
using db_internal::PutU32;
using db_internal::PutU64;


int32_t GetI32(const uint8_t* p) { return static_cast<int32_t>(GetU32(p)); }
int64_t GetI64(const uint8_t* p) { return static_cast<int64_t>(GetU64(p)); }

[[noreturn]] void Malformed(const std::string& what, const std::string& problem) {
  throw InputError(what + ": malformed blob: " + problem);
}

void CheckMultiple(size_t size, size_t element, const std::string& what) {
  if (size % element != 0) {
    Malformed(what, std::to_string(size) + " bytes is not a multiple of " +
                        std::to_string(element));
  }
}

}  // namespace

std::vector<uint8_t> EncodeKeypoints(const std::vector<Keypoint>& keypoints) {
  std::vector<uint8_t> out;
  out.reserve(keypoints.size() * kKeypointBlobBytes);
  for (const Keypoint& k : keypoints) {
    PutF32(k.u, &out);
    PutF32(k.v, &out);
    PutF32(k.raw_u, &out);
    PutF32(k.raw_v, &out);
    PutF32(k.angle_deg, &out);
    PutF32(static_cast<float>(k.octave), &out);
  }
  return out;
}

std::vector<Keypoint> DecodeKeypoints(const uint8_t* data, size_t size,
                                      const std::string& what) {
  CheckMultiple(size, kKeypointBlobBytes, what);
  const size_t n = size / kKeypointBlobBytes;
  std::vector<Keypoint> keypoints(n);
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* p = data + i * kKeypointBlobBytes;
    float values[6];
    for (int j = 0; j < 6; ++j) {
      values[j] = GetF32(p + 4 * j);
      if (!std::isfinite(values[j])) {
        Malformed(what, "keypoint " + std::to_string(i) + " has a non-finite value");
      }
    }
    const float octave = values[5];
    if (octave < 0 || octave > 255 || octave != std::floor(octave)) {
      Malformed(what, "keypoint " + std::to_string(i) +
                          " has octave " + std::to_string(octave) +
                          ", not a pyramid level");
    }
    Keypoint& k = keypoints[i];
    k.u = values[0];
    k.v = values[1];
    k.raw_u = values[2];
    k.raw_v = values[3];
    k.angle_deg = values[4];
    k.octave = static_cast<int>(octave);
  }
  return keypoints;
}

std::vector<uint8_t> DecodeDescriptors(const uint8_t* data, size_t size,
                                       size_t expected_count,
                                       const std::string& what) {
  if (size != expected_count * kDescriptorBytes) {
    Malformed(what, std::to_string(size) + " bytes for " +
                        std::to_string(expected_count) + " descriptors of " +
                        std::to_string(kDescriptorBytes) + " bytes");
  }
  return size == 0 ? std::vector<uint8_t>() : std::vector<uint8_t>(data, data + size);
}

std::vector<uint8_t> EncodeFramePairs(
    const std::vector<std::pair<int32_t, int32_t>>& pairs) {
  std::vector<uint8_t> out;
  out.reserve(pairs.size() * kFramePairBlobBytes);
  for (const auto& [a, b] : pairs) {
    PutU32(static_cast<uint32_t>(a), &out);
    PutU32(static_cast<uint32_t>(b), &out);
  }
  return out;
}

std::vector<std::pair<int32_t, int32_t>> DecodeFramePairs(
    const uint8_t* data, size_t size, const std::string& what) {
  CheckMultiple(size, kFramePairBlobBytes, what);
  const size_t n = size / kFramePairBlobBytes;
  std::vector<std::pair<int32_t, int32_t>> pairs(n);
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* p = data + i * kFramePairBlobBytes;
    pairs[i] = {GetI32(p), GetI32(p + 4)};
    if (pairs[i].first < 0 || pairs[i].second < 0) {
      Malformed(what, "pair " + std::to_string(i) + " has a negative keypoint index");
    }
  }
  return pairs;
}

std::vector<uint8_t> EncodePointMatches(const std::vector<PointMatch>& matches) {
  std::vector<uint8_t> out;
  out.reserve(matches.size() * kPointMatchBlobBytes);
  for (const PointMatch& m : matches) {
    PutU32(static_cast<uint32_t>(m.keypoint_idx), &out);
    PutU64(static_cast<uint64_t>(m.point_id), &out);
  }
  return out;
}

std::vector<PointMatch> DecodePointMatches(const uint8_t* data, size_t size,
                                           const std::string& what) {
  CheckMultiple(size, kPointMatchBlobBytes, what);
  const size_t n = size / kPointMatchBlobBytes;
  std::vector<PointMatch> matches(n);
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* p = data + i * kPointMatchBlobBytes;
    matches[i].keypoint_idx = GetI32(p);
    matches[i].point_id = GetI64(p + 4);
    if (matches[i].keypoint_idx < 0 || matches[i].point_id < 0) {
      Malformed(what, "match " + std::to_string(i) +
                          " has a negative keypoint index or point id");
    }
  }
  return matches;
}

std::array<uint8_t, kDescriptorBytes> DecodePointDescriptor(
    const uint8_t* data, size_t size, const std::string& what) {
  if (size != kDescriptorBytes) {
    Malformed(what, std::to_string(size) + " bytes, expected " +
                        std::to_string(kDescriptorBytes));
  }
  std::array<uint8_t, kDescriptorBytes> d;
  std::memcpy(d.data(), data, kDescriptorBytes);
  return d;
}

}  // namespace slamdb
