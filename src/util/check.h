// Checks for broken invariants and API misuse. A failed check throws
// slamdb::CheckError naming the file, line and the failed condition; expected
// failures (too few inliers, a lost frame) never use these.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace slamdb {

class CheckError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

// A user-caused failure at an I/O boundary (missing file, bad YAML, corrupt
// image, wrong database version). what() is one line naming the file and the
// problem; tools print it and exit non-zero.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace internal {
[[noreturn]] inline void ThrowCheck(const char* file, int line,
                                    const std::string& what) {
  std::ostringstream s;
  s << "check failed at " << file << ":" << line << ": " << what;
  throw CheckError(s.str());
}
}  // namespace internal

}  // namespace slamdb

#define THROW_CHECK(cond)                                            \
  do {                                                               \
    if (!(cond)) ::slamdb::internal::ThrowCheck(__FILE__, __LINE__, #cond); \
  } while (0)

#define THROW_CHECK_MSG(cond, msg)                                   \
  do {                                                               \
    if (!(cond)) {                                                   \
      std::ostringstream slamdb_check_s_;                            \
      slamdb_check_s_ << #cond << " (" << msg << ")";                \
      ::slamdb::internal::ThrowCheck(__FILE__, __LINE__,             \
                                     slamdb_check_s_.str());         \
    }                                                                \
  } while (0)

#define SLAMDB_CHECK_OP_(a, b, op)                                   \
  do {                                                               \
    const auto& slamdb_a_ = (a);                                     \
    const auto& slamdb_b_ = (b);                                     \
    if (!(slamdb_a_ op slamdb_b_)) {                                 \
      std::ostringstream slamdb_check_s_;                            \
      slamdb_check_s_ << #a " " #op " " #b " (" << slamdb_a_ << " vs " \
                      << slamdb_b_ << ")";                           \
      ::slamdb::internal::ThrowCheck(__FILE__, __LINE__,             \
                                     slamdb_check_s_.str());         \
    }                                                                \
  } while (0)

#define THROW_CHECK_EQ(a, b) SLAMDB_CHECK_OP_(a, b, ==)
#define THROW_CHECK_NE(a, b) SLAMDB_CHECK_OP_(a, b, !=)
#define THROW_CHECK_LT(a, b) SLAMDB_CHECK_OP_(a, b, <)
#define THROW_CHECK_LE(a, b) SLAMDB_CHECK_OP_(a, b, <=)
#define THROW_CHECK_GT(a, b) SLAMDB_CHECK_OP_(a, b, >)
#define THROW_CHECK_GE(a, b) SLAMDB_CHECK_OP_(a, b, >=)
