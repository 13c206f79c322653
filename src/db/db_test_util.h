// Helpers for the db layer's unit and integration tests (not for production
// code): unique temporary database paths, deterministic frame records, and a
// dump of a whole database for comparing contents.
#pragma once

#include <sqlite3.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "db/database.h"
#include "scene/frame_record.h"
#include "scene/map_point.h"

namespace slamdb {
namespace test {

// A unique, not yet existing path in the system temp folder; the database
// file and its -wal/-shm/-journal siblings are removed on destruction.
class TempPath {
 public:
  explicit TempPath(const std::string& name) {
    static std::atomic<int> counter{0};
    path_ = (std::filesystem::temp_directory_path() /
             ("slamdb_test_" + name + "_" + std::to_string(getpid()) + "_" +
              std::to_string(counter++) + ".db"))
                .string();
    Remove();
  }
  ~TempPath() { Remove(); }
  TempPath(const TempPath&) = delete;
  TempPath& operator=(const TempPath&) = delete;

  const std::string& path() const { return path_; }

 private:
  void Remove() const {
    for (const char* suffix : {"", "-wal", "-shm", "-journal"}) {
      std::remove((path_ + suffix).c_str());
    }
  }
  std::string path_;
};

inline Rigid3d MakePose(double seed) {
  return Rigid3d(Eigen::Quaterniond(1.0, 0.1 * seed, -0.05 * seed, 0.02),
                 Eigen::Vector3d(0.3 * seed, -0.1, 2.0 + seed));
}

// A frame with `num_keypoints` random keypoints and descriptors, matches to
// the previous frame and point matches, all determined by frame_id. Posed
// statuses get a final pose in `map_id`; untracked ones get `reason`.
inline FrameRecord MakeFrameRecord(frame_t frame_id, FrameStatus status,
                                   int num_keypoints = 40, map_t map_id = 0,
                                   FailureReason reason = FailureReason::kTrackingFailed) {
  std::mt19937 rng(static_cast<uint32_t>(1000 + frame_id));
  std::uniform_real_distribution<float> px(0.f, 640.f);
  std::uniform_real_distribution<float> angle(0.f, 359.9f);
  std::uniform_int_distribution<int> octave(0, 7);
  std::uniform_int_distribution<int> byte(0, 255);
  FrameRecord r;
  r.frame_id = frame_id;
  r.camera_id = 1;
  r.timestamp = 1.5 + 0.05 * static_cast<double>(frame_id);
  r.image_path = "images/" + std::to_string(frame_id) + ".png";
  r.status = status;
  const bool posed = status == FrameStatus::kTracked || status == FrameStatus::kRecovered;
  r.reason = posed ? FailureReason::kNone : reason;
  r.map_id = map_id;
  r.rough_cam_from_world = MakePose(static_cast<double>(frame_id) + 0.25);
  if (posed) r.cam_from_world = MakePose(static_cast<double>(frame_id));
  r.track_ms = 12.5 + static_cast<double>(frame_id % 7);
  r.extract_ms = 6.25;
  r.is_keyframe = frame_id % 5 == 0;
  r.reference_keyframe_id = frame_id - frame_id % 5;
  for (int i = 0; i < num_keypoints; ++i) {
    Keypoint k;
    k.raw_u = px(rng);
    k.raw_v = px(rng) * 0.75f;
    k.u = k.raw_u + 0.5f;
    k.v = k.raw_v - 0.25f;
    k.angle_deg = angle(rng);
    k.octave = octave(rng);
    r.keypoints.push_back(k);
  }
  for (int i = 0; i < num_keypoints * kDescriptorBytes; ++i) {
    r.descriptors.push_back(static_cast<uint8_t>(byte(rng)));
  }
  if (frame_id > 0 && num_keypoints > 0) {
    FrameMatches m;
    m.other_frame_id = frame_id - 1;
    m.kind = "reference";
    for (int i = 0; i < num_keypoints; i += 2) m.pairs.emplace_back(i, (i * 7) % num_keypoints);
    r.frame_matches.push_back(m);
  }
  for (int i = 1; i < num_keypoints; i += 3) {
    r.point_matches.push_back({i, 100 * frame_id + i});
  }
  r.num_matched_points = posed ? static_cast<int>(r.point_matches.size()) : 0;
  return r;
}

// Every table of the database, rows ordered by all columns, one line per
// row, blobs as hex: equal strings mean equal contents.
inline std::string DumpDatabase(sqlite3* db) {
  std::ostringstream out;
  std::vector<std::string> tables;
  {
    sqlite3_stmt* s = nullptr;
    sqlite3_prepare_v2(db, "SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name",
                       -1, &s, nullptr);
    while (sqlite3_step(s) == SQLITE_ROW) {
      tables.emplace_back(reinterpret_cast<const char*>(sqlite3_column_text(s, 0)));
    }
    sqlite3_finalize(s);
  }
  for (const std::string& table : tables) {
    sqlite3_stmt* s = nullptr;
    sqlite3_prepare_v2(db, ("SELECT * FROM " + table).c_str(), -1, &s, nullptr);
    const int columns = sqlite3_column_count(s);
    sqlite3_finalize(s);
    std::string sql = "SELECT * FROM " + table + " ORDER BY ";
    for (int i = 1; i <= columns; ++i) sql += (i > 1 ? ", " : "") + std::to_string(i);
    sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr);
    out << "table " << table << "\n";
    while (sqlite3_step(s) == SQLITE_ROW) {
      for (int i = 0; i < columns; ++i) {
        if (i) out << '|';
        switch (sqlite3_column_type(s, i)) {
          case SQLITE_NULL:
            out << "NULL";
            break;
          case SQLITE_BLOB: {
            const auto* p = static_cast<const uint8_t*>(sqlite3_column_blob(s, i));
            const int n = sqlite3_column_bytes(s, i);
            out << "x'";
            char hex[3];
            for (int j = 0; j < n; ++j) {
              std::snprintf(hex, sizeof(hex), "%02x", p[j]);
              out << hex;
            }
            out << "'";
            break;
          }
          case SQLITE_FLOAT: {
            char buffer[32];
            std::snprintf(buffer, sizeof(buffer), "%.17g", sqlite3_column_double(s, i));
            out << buffer;
            break;
          }
          default:
            out << reinterpret_cast<const char*>(sqlite3_column_text(s, i));
        }
      }
      out << "\n";
    }
    sqlite3_finalize(s);
  }
  return out.str();
}

// The opening of a small hand-made run in `db`: the run row (version
// "test", `dataset_path`, a fixed start time, so that two such databases
// compare equal), a 640x480 pinhole camera with f = 500 and the principal
// point at the centre, and map 0 (an initialization at frame 0).
inline void WriteSmallRunHeader(Database* db, const std::string& dataset_path = "") {
  RunInfo run;
  run.program_version = "test";
  run.started_at = "2024-05-01T12:00:00Z";
  run.config_yaml = "{}";
  run.dataset_path = dataset_path;
  db->WriteRun(run);
  Camera camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = camera.fy = 500;
  camera.cx = 319.5;
  camera.cy = 239.5;
  db->WriteCamera(camera);
  db->WriteMap({0, 0, MapReason::kInit});
}

}  // namespace test
}  // namespace slamdb
