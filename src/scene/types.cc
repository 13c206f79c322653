#include "scene/types.h"

#include <utility>

namespace slamdb {

namespace {

template <typename E, size_t N>
const char* Lookup(const std::pair<E, const char*> (&table)[N], E e) {
  for (const auto& [k, v] : table) {
    if (k == e) return v;
  }
  return "?";
}

template <typename E, size_t N>
std::optional<E> Reverse(const std::pair<E, const char*> (&table)[N],
                         const std::string& s) {
  for (const auto& [k, v] : table) {
    if (s == v) return k;
  }
  return std::nullopt;
}

constexpr std::pair<FrameStatus, const char*> kStatus[] = {
    {FrameStatus::kTracked, "tracked"},
    {FrameStatus::kRecovered, "recovered"},
    {FrameStatus::kLost, "lost"},
    {FrameStatus::kUnrecoverable, "unrecoverable"},
};

constexpr std::pair<FailureReason, const char*> kReason[] = {
    {FailureReason::kNone, "none"},
    {FailureReason::kNotInitialized, "not_initialized"},
    {FailureReason::kNoParallax, "no_parallax"},
    {FailureReason::kTooFewFeatures, "too_few_features"},
    {FailureReason::kTooFewMatches, "too_few_matches"},
    {FailureReason::kTrackingFailed, "tracking_failed"},
    {FailureReason::kRelocalizationFailed, "relocalization_failed"},
    {FailureReason::kUnreadableImage, "unreadable_image"},
    {FailureReason::kPnpFailed, "pnp_failed"},
};

constexpr std::pair<PointOrigin, const char*> kOrigin[] = {
    {PointOrigin::kTracking, "tracking"},
    {PointOrigin::kRecovery, "recovery"},
};

constexpr std::pair<EventType, const char*> kEvent[] = {
    {EventType::kInit, "init"},
    {EventType::kReinit, "reinit"},
    {EventType::kRelocalization, "relocalization"},
    {EventType::kLost, "lost"},
    {EventType::kRecoveryStart, "recovery_start"},
    {EventType::kRecoveryEnd, "recovery_end"},
    {EventType::kResume, "resume"},
    {EventType::kMapLoaded, "map_loaded"},
    {EventType::kLoop, "loop"},
    {EventType::kMerge, "merge"},
};

constexpr std::pair<MapReason, const char*> kMapReason[] = {
    {MapReason::kInit, "init"},
    {MapReason::kReinit, "reinit"},
    {MapReason::kResume, "resume"},
    {MapReason::kLoaded, "loaded"},
};

}  // namespace

const char* ToString(FrameStatus s) { return Lookup(kStatus, s); }
const char* ToString(FailureReason r) { return Lookup(kReason, r); }
const char* ToString(PointOrigin o) { return Lookup(kOrigin, o); }
const char* ToString(EventType e) { return Lookup(kEvent, e); }
const char* ToString(MapReason r) { return Lookup(kMapReason, r); }

std::optional<FrameStatus> FrameStatusFromString(const std::string& s) {
  return Reverse(kStatus, s);
}
std::optional<FailureReason> FailureReasonFromString(const std::string& s) {
  return Reverse(kReason, s);
}
std::optional<PointOrigin> PointOriginFromString(const std::string& s) {
  return Reverse(kOrigin, s);
}
std::optional<EventType> EventTypeFromString(const std::string& s) {
  return Reverse(kEvent, s);
}
std::optional<MapReason> MapReasonFromString(const std::string& s) {
  return Reverse(kMapReason, s);
}

}  // namespace slamdb
