#include "db/blob.h"

#include <cmath>
#include <cstring>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "util/check.h"

namespace slamdb {
namespace {

using ::testing::HasSubstr;

// Expects `f` to throw InputError whose message contains every substring.
template <typename F>
void ExpectInputError(F f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no InputError thrown";
  } catch (const InputError& e) {
    for (const std::string& part : parts) EXPECT_THAT(e.what(), HasSubstr(part));
  }
}

TEST(Blob, KeypointLayoutIsLittleEndianFloat32) {
  Keypoint k;
  k.u = 1.0f;        // 0x3f800000
  k.v = -2.0f;       // 0xc0000000
  k.raw_u = 0.5f;    // 0x3f000000
  k.raw_v = 3.0f;    // 0x40400000
  k.angle_deg = 90;  // 0x42b40000
  k.octave = 2;      // 0x40000000
  const std::vector<uint8_t> blob = EncodeKeypoints({k});
  const std::vector<uint8_t> expected = {
      0x00, 0x00, 0x80, 0x3f, 0x00, 0x00, 0x00, 0xc0, 0x00, 0x00, 0x00, 0x3f,
      0x00, 0x00, 0x40, 0x40, 0x00, 0x00, 0xb4, 0x42, 0x00, 0x00, 0x00, 0x40};
  EXPECT_EQ(blob, expected);
}

TEST(Blob, KeypointsRoundTrip) {
  std::vector<Keypoint> keypoints;
  for (int i = 0; i < 50; ++i) {
    Keypoint k;
    k.u = 0.1f * i + 0.3f;
    k.v = 479.9f - i;
    k.raw_u = k.u - 1e-3f;
    k.raw_v = k.v + 7.f;
    k.angle_deg = std::fmod(7.3f * i, 360.f);
    k.octave = i % 8;
    keypoints.push_back(k);
  }
  const std::vector<uint8_t> blob = EncodeKeypoints(keypoints);
  ASSERT_EQ(blob.size(), keypoints.size() * kKeypointBlobBytes);
  const std::vector<Keypoint> decoded = DecodeKeypoints(blob.data(), blob.size(), "t");
  ASSERT_EQ(decoded.size(), keypoints.size());
  for (size_t i = 0; i < keypoints.size(); ++i) {
    EXPECT_EQ(decoded[i].u, keypoints[i].u);
    EXPECT_EQ(decoded[i].v, keypoints[i].v);
    EXPECT_EQ(decoded[i].raw_u, keypoints[i].raw_u);
    EXPECT_EQ(decoded[i].raw_v, keypoints[i].raw_v);
    EXPECT_EQ(decoded[i].angle_deg, keypoints[i].angle_deg);
    EXPECT_EQ(decoded[i].octave, keypoints[i].octave);
  }
  EXPECT_TRUE(DecodeKeypoints(nullptr, 0, "t").empty());
}

TEST(Blob, MalformedKeypointsAreInputErrors) {
  std::vector<uint8_t> blob = EncodeKeypoints({Keypoint(), Keypoint()});
  ExpectInputError([&] { DecodeKeypoints(blob.data(), 25, "db: frame 3 keypoints"); },
                   {"db: frame 3 keypoints", "25 bytes"});
  // Octave 1.5 (0x3fc00000) is not a pyramid level.
  std::vector<uint8_t> bad = blob;
  const uint8_t half[4] = {0x00, 0x00, 0xc0, 0x3f};
  std::memcpy(bad.data() + 24 + 20, half, 4);
  ExpectInputError([&] { DecodeKeypoints(bad.data(), bad.size(), "kp"); },
                   {"kp", "keypoint 1", "octave"});
  // A NaN position.
  bad = blob;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(bad.data(), &nan, 4);
  ExpectInputError([&] { DecodeKeypoints(bad.data(), bad.size(), "kp"); },
                   {"keypoint 0", "non-finite"});
}

TEST(Blob, DescriptorsNeedTheKeypointCount) {
  const std::vector<uint8_t> bytes(64, 7);
  EXPECT_EQ(DecodeDescriptors(bytes.data(), 64, 2, "d"), bytes);
  ExpectInputError([&] { DecodeDescriptors(bytes.data(), 64, 3, "db: descriptors"); },
                   {"db: descriptors", "64 bytes for 3 descriptors"});
  EXPECT_TRUE(DecodeDescriptors(nullptr, 0, 0, "d").empty());
}

TEST(Blob, FramePairsLayoutAndRoundTrip) {
  const std::vector<std::pair<int32_t, int32_t>> pairs = {{1, 258}, {70000, 0}};
  const std::vector<uint8_t> blob = EncodeFramePairs(pairs);
  const std::vector<uint8_t> expected = {0x01, 0x00, 0x00, 0x00, 0x02, 0x01, 0x00, 0x00,
                                         0x70, 0x11, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00};
  EXPECT_EQ(blob, expected);
  EXPECT_EQ(DecodeFramePairs(blob.data(), blob.size(), "p"), pairs);
  ExpectInputError([&] { DecodeFramePairs(blob.data(), 12, "pairs"); },
                   {"pairs", "not a multiple of 8"});
  const std::vector<uint8_t> negative = EncodeFramePairs({{-1, 3}});
  ExpectInputError([&] { DecodeFramePairs(negative.data(), negative.size(), "pairs"); },
                   {"negative"});
}

TEST(Blob, PointMatchesLayoutAndRoundTrip) {
  const std::vector<PointMatch> matches = {{3, 0x0102030405060708LL}, {9, 42}};
  const std::vector<uint8_t> blob = EncodePointMatches(matches);
  ASSERT_EQ(blob.size(), 24u);
  const std::vector<uint8_t> first = {0x03, 0x00, 0x00, 0x00, 0x08, 0x07,
                                      0x06, 0x05, 0x04, 0x03, 0x02, 0x01};
  EXPECT_EQ(std::vector<uint8_t>(blob.begin(), blob.begin() + 12), first);
  const std::vector<PointMatch> decoded = DecodePointMatches(blob.data(), blob.size(), "m");
  ASSERT_EQ(decoded.size(), 2u);
  EXPECT_EQ(decoded[0].keypoint_idx, 3);
  EXPECT_EQ(decoded[0].point_id, 0x0102030405060708LL);
  EXPECT_EQ(decoded[1].keypoint_idx, 9);
  EXPECT_EQ(decoded[1].point_id, 42);
  ExpectInputError([&] { DecodePointMatches(blob.data(), 16, "db: point matches"); },
                   {"db: point matches", "not a multiple of 12"});
}

TEST(Blob, PointDescriptorIs32Bytes) {
  std::vector<uint8_t> bytes(32);
  for (int i = 0; i < 32; ++i) bytes[i] = static_cast<uint8_t>(i * 3);
  const auto d = DecodePointDescriptor(bytes.data(), 32, "p");
  EXPECT_TRUE(std::equal(d.begin(), d.end(), bytes.begin()));
  ExpectInputError([&] { DecodePointDescriptor(bytes.data(), 31, "point 7"); },
                   {"point 7", "31 bytes"});
}

}  // namespace
}  // namespace slamdb
