// Id types and the enumerations stored in the database. The string names are
// the codes the schema's lookup tables hold (schema/slamdb.sql).
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>

namespace slamdb {

using frame_t = int64_t;     // Input index of a frame, 0-based.
using point3d_t = int64_t;   // Map point id.
using map_t = int64_t;       // Map id (one per (re)initialization).
using camera_t = int64_t;

constexpr frame_t kInvalidFrameId = -1;
constexpr point3d_t kInvalidPoint3dId = -1;
constexpr map_t kInvalidMapId = -1;

enum class FrameStatus { kTracked, kRecovered, kLost, kUnrecoverable };

// Why a frame has no online pose (or why recovery gave up on it).
enum class FailureReason {
  kNone,
  kNotInitialized,       // Before the first map existed, initializer not tried.
  kNoParallax,           // Initializer: too little parallax / standby.
  kTooFewFeatures,       // Too few keypoints extracted.
  kTooFewMatches,        // Too few matches to the reference / map.
  kTrackingFailed,       // Pose optimization rejected the frame.
  kRelocalizationFailed, // Lost and relocalization found no pose.
  kUnreadableImage,      // The image file could not be decoded.
  kPnpFailed,            // Recovery: PnP did not reach the tolerance.
};

enum class PointOrigin { kTracking, kRecovery };

enum class EventType {
  kInit,
  kReinit,
  kRelocalization,
  kLost,
  kRecoveryStart,
  kRecoveryEnd,
  kResume,
  kMapLoaded,
  kLoop,
  kMerge,
};

enum class MapReason { kInit, kReinit, kResume, kLoaded };

const char* ToString(FrameStatus s);
const char* ToString(FailureReason r);
const char* ToString(PointOrigin o);
const char* ToString(EventType e);
const char* ToString(MapReason r);

// Inverse of ToString; nullopt for unknown codes.
std::optional<FrameStatus> FrameStatusFromString(const std::string& s);
std::optional<FailureReason> FailureReasonFromString(const std::string& s);
std::optional<PointOrigin> PointOriginFromString(const std::string& s);
std::optional<EventType> EventTypeFromString(const std::string& s);
std::optional<MapReason> MapReasonFromString(const std::string& s);

}  // namespace slamdb
