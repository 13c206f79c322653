#include "io/trajectory.h"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "util/check.h"
#include "util/output_path.h"
#include "util/string_util.h"
#include "util/yaml.h"

namespace slamdb {

std::vector<StampedPose> ReadTumTrajectory(const std::string& path) {
  const std::string text = ReadFileToString(path);
  std::vector<StampedPose> poses;
  std::istringstream in(text);
  std::string line;
  int line_number = 0;
  int previous_line = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const std::string t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::string where = path + ":" + std::to_string(line_number) + ": ";
    const std::vector<std::string> fields = SplitFields(t, " \t\r");
    if (fields.size() != 8) {
      throw InputError(where +
                       "expected 8 fields 'timestamp tx ty tz qx qy "
                       "qz qw', got " +
                       std::to_string(fields.size()));
    }
    double v[8];
    for (int i = 0; i < 8; ++i) {
      const std::optional<double> d = ParseFiniteDouble(fields[i]);
      if (!d) {
        throw InputError(where + "field " + std::to_string(i + 1) +
                         ": expected a finite number, got " +
                         QuoteForMessage(fields[i]));
      }
      v[i] = *d;
    }
    if (!poses.empty() && v[0] <= poses.back().timestamp) {
      throw InputError(where + "timestamp " + fields[0] +
                       " is not after the previous one (line " +
                       std::to_string(previous_line) + ")");
    }
    // TUM order is qx qy qz qw; Eigen's constructor takes w first.
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    const double norm = q.norm();
    if (!std::isfinite(norm) || norm < 1e-12) {
      throw InputError(where + "quaternion has zero length");
    }
    StampedPose pose;
    pose.timestamp = v[0];
    pose.world_from_cam = Rigid3d(q, Eigen::Vector3d(v[1], v[2], v[3]));
    poses.push_back(pose);
    previous_line = line_number;
  }
  return poses;
}

void WriteTumTrajectory(const std::string& path,
                        const std::vector<StampedPose>& poses,
                        const std::string& header_comment) {
  std::ostringstream s;
  std::istringstream comment_lines(header_comment);
  std::string line;
  while (std::getline(comment_lines, line)) s << "# " << line << "\n";
  s << "# timestamp tx ty tz qx qy qz qw\n";
  s << std::fixed << std::setprecision(9);
  for (const StampedPose& pose : poses) {
    const Eigen::Quaterniond q = pose.world_from_cam.rotation.normalized();
    const Eigen::Vector3d& t = pose.world_from_cam.translation;
    THROW_CHECK_MSG(std::isfinite(pose.timestamp) && t.allFinite() &&
                        q.coeffs().allFinite(),
                    "non-finite pose at timestamp " << pose.timestamp);
    s << pose.timestamp << " " << t.x() << " " << t.y() << " " << t.z() << " "
      << q.x() << " " << q.y() << " " << q.z() << " " << q.w() << "\n";
  }
  WriteFileAtomically(path, s.str());
}

}  // namespace slamdb
