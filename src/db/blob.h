// Encoding and decoding of the database's blob columns, exactly as documented
// at the top of schema/slamdb.sql: little-endian, packed, no header, on any
// host byte order.
//
// Decoders validate the size (and the values that have a valid range) and
// throw InputError "WHAT: PROBLEM" on a malformed blob, where WHAT names the
// blob's origin (e.g. "run.db: frame 12 keypoints"). They never read out of
// bounds, so they are safe to fuzz. `data` may be null when `size` is 0.
//
// Thread safety: pure functions.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "features/keypoint.h"
#include "scene/frame_record.h"

namespace slamdb {

// Bytes per element of each blob layout.
constexpr size_t kKeypointBlobBytes = 24;    // 6 x float32.
constexpr size_t kFramePairBlobBytes = 8;    // 2 x int32.
constexpr size_t kPointMatchBlobBytes = 12;  // int32 + int64.

// frame_features.keypoints: u, v, raw_u, raw_v, angle_deg, octave (float32).
std::vector<uint8_t> EncodeKeypoints(const std::vector<Keypoint>& keypoints);
// Throws unless size is a multiple of 24, every value is finite and every
// octave is a non-negative integer.
std::vector<Keypoint> DecodeKeypoints(const uint8_t* data, size_t size,
                                      const std::string& what);

// frame_features.descriptors: num_keypoints x 32 bytes, stored as is. Throws
// unless size == expected_count * kDescriptorBytes.
std::vector<uint8_t> DecodeDescriptors(const uint8_t* data, size_t size,
                                       size_t expected_count,
                                       const std::string& what);

// frame_matches.pairs: (keypoint index here, keypoint index in the other
// frame) as int32. Throws unless size is a multiple of 8 and no index is
// negative.
std::vector<uint8_t> EncodeFramePairs(
    const std::vector<std::pair<int32_t, int32_t>>& pairs);
std::vector<std::pair<int32_t, int32_t>> DecodeFramePairs(
    const uint8_t* data, size_t size, const std::string& what);

// frame_point_matches.pairs: int32 keypoint index, int64 point id. Throws
// unless size is a multiple of 12 and no index or id is negative.
std::vector<uint8_t> EncodePointMatches(const std::vector<PointMatch>& matches);
std::vector<PointMatch> DecodePointMatches(const uint8_t* data, size_t size,
                                           const std::string& what);

// map_points.descriptor: exactly 32 bytes.
std::array<uint8_t, kDescriptorBytes> DecodePointDescriptor(
    const uint8_t* data, size_t size, const std::string& what);

}  // namespace slamdb
