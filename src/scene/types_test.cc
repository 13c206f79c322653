#include "scene/types.h"

#include <gtest/gtest.h>

namespace slamdb {
namespace {

TEST(Types, StringCodesRoundTrip) {
  for (auto s : {FrameStatus::kTracked, FrameStatus::kRecovered,
                 FrameStatus::kLost, FrameStatus::kUnrecoverable}) {
    EXPECT_EQ(FrameStatusFromString(ToString(s)), s);
  }
  for (int r = 0; r <= static_cast<int>(FailureReason::kPnpFailed); ++r) {
    const auto reason = static_cast<FailureReason>(r);
    EXPECT_EQ(FailureReasonFromString(ToString(reason)), reason);
  }
  for (int e = 0; e <= static_cast<int>(EventType::kMerge); ++e) {
    const auto ev = static_cast<EventType>(e);
    EXPECT_EQ(EventTypeFromString(ToString(ev)), ev);
  }
  EXPECT_FALSE(FrameStatusFromString("bogus"));
}

}  // namespace
}  // namespace slamdb
