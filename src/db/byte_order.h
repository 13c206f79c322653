// Little-endian scalar writers and readers, independent of the host's byte
// order: the layouts of slamdb's blobs and of COLMAP's (COLMAP memcpys in
// host order; the hosts it runs on are little-endian).
#pragma once

#include <cstdint>
#include <cstring>
#include <vector>

namespace slamdb {
namespace db_internal {

inline void PutU32(uint32_t v, std::vector<uint8_t>* out) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<uint8_t>(v >> (8 * i)));
}

inline void PutU64(uint64_t v, std::vector<uint8_t>* out) {
  for (int i = 0; i < 8; ++i) out->push_back(static_cast<uint8_t>(v >> (8 * i)));
}

inline void PutF32(float f, std::vector<uint8_t>* out) {
  uint32_t bits;
  static_assert(sizeof(bits) == sizeof(f), "float32 expected");
  std::memcpy(&bits, &f, sizeof(f));
  PutU32(bits, out);
}

inline void PutF64(double d, std::vector<uint8_t>* out) {
  uint64_t bits;
  static_assert(sizeof(bits) == sizeof(d), "float64 expected");
  std::memcpy(&bits, &d, sizeof(d));
  PutU64(bits, out);
}

inline uint32_t GetU32(const uint8_t* p) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(p[i]) << (8 * i);
  return v;
}

inline uint64_t GetU64(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(p[i]) << (8 * i);
  return v;
}

inline float GetF32(const uint8_t* p) {
  const uint32_t bits = GetU32(p);
  float f;
  std::memcpy(&f, &bits, sizeof(f));
  return f;
}

inline double GetF64(const uint8_t* p) {
  const uint64_t bits = GetU64(p);
  double d;
  std::memcpy(&d, &bits, sizeof(d));
  return d;
}

}  // namespace db_internal
}  // namespace slamdb
