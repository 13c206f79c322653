#include "export/colmap_model.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "util/check.h"
#include "util/output_path.h"

namespace slamdb {
namespace {

// COLMAP 3.8's models, in id order.
constexpr ColmapCameraModelInfo kCameraModels[] = {{0, "SIMPLE_PINHOLE", 3},
                                                   {1, "PINHOLE", 4},
                                                   {2, "SIMPLE_RADIAL", 4},
                                                   {3, "RADIAL", 5},
                                                   {4, "OPENCV", 8},
                                                   {5, "OPENCV_FISHEYE", 8},
                                                   {6, "FULL_OPENCV", 12},
                                                   {7, "FOV", 5},
                                                   {8, "SIMPLE_RADIAL_FISHEYE", 4},
                                                   {9, "RADIAL_FISHEYE", 5},
                                                   {10, "THIN_PRISM_FISHEYE", 12}};

constexpr char kCamerasName[] = "cameras";
constexpr char kImagesName[] = "images";
constexpr char kPointsName[] = "points3D";

std::string FilePath(const std::string& dir, const char* name, const char* extension) {
  return JoinPath(dir, std::string(name) + extension);
}

// What COLMAP's streams print with precision(17): printf's %.17g.
std::string Number(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof(buffer), "%.17g", v);
  return buffer;
}

Eigen::Vector4d NormalizedQvec(const Eigen::Vector4d& qvec) {
  const double norm = qvec.norm();
  return norm > 0 ? Eigen::Vector4d(qvec / norm) : Eigen::Vector4d(1, 0, 0, 0);
}

// Observations per image and per point, as COLMAP computes its header means.
double MeanOrZero(int64_t total, size_t count) {
  return count == 0 ? 0.0 : static_cast<double>(total) / static_cast<double>(count);
}

// ---------------------------------------------------------------------------
// Text.

std::string CamerasText(const ColmapModel& model) {
  std::string out =
      "# Camera list with one line of data per camera:\n"
      "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
      "# Number of cameras: " +
      std::to_string(model.cameras.size()) + "\n";
  for (const ColmapCamera& c : model.cameras) {
    out += std::to_string(c.camera_id) + " " + FindColmapCameraModel(c.model_id)->name + " " +
           std::to_string(c.width) + " " + std::to_string(c.height);
    for (double p : c.params) out += " " + Number(p);
    out += "\n";
  }
  return out;
}

std::string ImagesText(const ColmapModel& model) {
  std::string out =
      "# Image list with two lines of data per image:\n"
      "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
      "#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
      "# Number of images: " +
      std::to_string(model.images.size()) + ", mean observations per image: " +
      Number(MeanOrZero(model.NumObservations(), model.images.size())) + "\n";
  for (const ColmapImage& image : model.images) {
    const Eigen::Vector4d q = NormalizedQvec(image.qvec);
    out += std::to_string(image.image_id);
    for (int i = 0; i < 4; ++i) out += " " + Number(q(i));
    for (int i = 0; i < 3; ++i) out += " " + Number(image.tvec(i));
    out += " " + std::to_string(image.camera_id) + " " + image.name + "\n";
    std::string line;
    for (const ColmapPoint2D& p : image.points2d) {
      if (!line.empty()) line += " ";
      line += Number(p.xy.x()) + " " + Number(p.xy.y()) + " " +
              (p.point3d_id == kColmapInvalidPoint3dId ? std::string("-1")
                                                       : std::to_string(p.point3d_id));
    }
    out += line + "\n";
  }
  return out;
}

std::string PointsText(const ColmapModel& model) {
  std::string out =
      "# 3D point list with one line of data per point:\n"
      "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
      "# Number of points: " +
      std::to_string(model.points3d.size()) +
      ", mean track length: " + Number(MeanOrZero(model.NumObservations(), model.points3d.size())) +
      "\n";
  for (const ColmapPoint3D& p : model.points3d) {
    out += std::to_string(p.point3d_id);
    for (int i = 0; i < 3; ++i) out += " " + Number(p.xyz(i));
    for (int i = 0; i < 3; ++i) out += " " + std::to_string(static_cast<int>(p.rgb[i]));
    out += " " + Number(p.error);
    for (const ColmapTrackElement& e : p.track) {
      out += " " + std::to_string(e.image_id) + " " + std::to_string(e.point2d_idx);
    }
    out += "\n";
  }
  return out;
}

// Whitespace-separated tokens of the data lines of a text file, with their
// line numbers; comment lines (#) are skipped, blank lines kept (an image
// without points has a blank POINTS2D line).
struct TextLine {
  int number = 0;
  std::vector<std::string> tokens;
};

class TextReader {
 public:
  explicit TextReader(const std::string& path) : path_(path) {
    std::istringstream in(ReadFileToString(path));
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      const size_t first = line.find_first_not_of(" \t");
      if (first != std::string::npos && line[first] == '#') continue;
      TextLine l;
      l.number = number;
      std::istringstream tokens(line);
      std::string token;
      while (tokens >> token) l.tokens.push_back(token);
      lines_.push_back(std::move(l));
    }
  }

  // The next line, skipping blank ones (skip_blank) or not.
  const TextLine* Next(bool skip_blank) {
    while (next_ < lines_.size()) {
      const TextLine& l = lines_[next_++];
      if (!skip_blank || !l.tokens.empty()) return &l;
    }
    return nullptr;
  }

  [[noreturn]] void Fail(const TextLine& line, const std::string& problem) const {
    throw InputError(path_ + ":" + std::to_string(line.number) + ": " + problem);
  }

  double Double(const TextLine& line, size_t i) const {
    const std::string& s = Token(line, i);
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end != '\0' || errno == ERANGE) {
      Fail(line, "'" + s + "' is not a number");
    }
    return v;
  }

  // An unsigned integer no larger than max; "-1" reads as `minus_one` when
  // that is allowed (not 0).
  uint64_t Unsigned(const TextLine& line, size_t i, uint64_t max, uint64_t minus_one = 0) const {
    const std::string& s = Token(line, i);
    if (minus_one != 0 && s == "-1") return minus_one;
    char* end = nullptr;
    errno = 0;
    const unsigned long long v = std::strtoull(s.c_str(), &end, 10);
    if (s.empty() || s[0] == '-' || end == s.c_str() || *end != '\0' || errno == ERANGE ||
        v > max) {
      Fail(line, "'" + s + "' is not an integer in [0, " + std::to_string(max) + "]");
    }
    return v;
  }

 private:
  const std::string& Token(const TextLine& line, size_t i) const {
    if (i >= line.tokens.size()) Fail(line, "too few values");
    return line.tokens[i];
  }

  std::string path_;
  std::vector<TextLine> lines_;
  size_t next_ = 0;
};

constexpr uint64_t kMaxU32 = std::numeric_limits<uint32_t>::max();
constexpr uint64_t kMaxU64 = std::numeric_limits<uint64_t>::max();

std::vector<ColmapCamera> ReadCamerasText(const std::string& path) {
  TextReader reader(path);
  std::vector<ColmapCamera> cameras;
  while (const TextLine* line = reader.Next(true)) {
    ColmapCamera c;
    c.camera_id = static_cast<uint32_t>(reader.Unsigned(*line, 0, kMaxU32));
    const ColmapCameraModelInfo* model =
        line->tokens.size() > 1 ? FindColmapCameraModel(line->tokens[1]) : nullptr;
    if (model == nullptr) reader.Fail(*line, "unknown camera model");
    c.model_id = model->id;
    c.width = reader.Unsigned(*line, 2, kMaxU64);
    c.height = reader.Unsigned(*line, 3, kMaxU64);
    if (line->tokens.size() != 4 + static_cast<size_t>(model->num_params)) {
      reader.Fail(*line, std::string(model->name) + " needs " + std::to_string(model->num_params) +
                             " parameters");
    }
    for (int i = 0; i < model->num_params; ++i) c.params.push_back(reader.Double(*line, 4 + i));
    cameras.push_back(std::move(c));
  }
  return cameras;
}

std::vector<ColmapImage> ReadImagesText(const std::string& path) {
  TextReader reader(path);
  std::vector<ColmapImage> images;
  while (const TextLine* line = reader.Next(true)) {
    if (line->tokens.size() != 10) {
      reader.Fail(*line, "an image line has 10 values (ID, QW..QZ, TX..TZ, CAMERA_ID, NAME)");
    }
    ColmapImage image;
    image.image_id = static_cast<uint32_t>(reader.Unsigned(*line, 0, kMaxU32));
    for (int i = 0; i < 4; ++i) image.qvec(i) = reader.Double(*line, 1 + i);
    for (int i = 0; i < 3; ++i) image.tvec(i) = reader.Double(*line, 5 + i);
    image.camera_id = static_cast<uint32_t>(reader.Unsigned(*line, 8, kMaxU32));
    image.name = line->tokens[9];
    const TextLine* points = reader.Next(false);
    if (points == nullptr) reader.Fail(*line, "no POINTS2D line after the image line");
    if (points->tokens.size() % 3 != 0) {
      reader.Fail(*points, "POINTS2D needs triples (X, Y, POINT3D_ID)");
    }
    for (size_t i = 0; i < points->tokens.size(); i += 3) {
      ColmapPoint2D p;
      p.xy = Eigen::Vector2d(reader.Double(*points, i), reader.Double(*points, i + 1));
      p.point3d_id = reader.Unsigned(*points, i + 2, kMaxU64 - 1, kColmapInvalidPoint3dId);
      image.points2d.push_back(p);
    }
    images.push_back(std::move(image));
  }
  return images;
}

std::vector<ColmapPoint3D> ReadPointsText(const std::string& path) {
  TextReader reader(path);
  std::vector<ColmapPoint3D> points;
  while (const TextLine* line = reader.Next(true)) {
    if (line->tokens.size() < 8 || line->tokens.size() % 2 != 0) {
      reader.Fail(*line,
                  "a point line has ID, X, Y, Z, R, G, B, ERROR and (IMAGE_ID, "
                  "POINT2D_IDX) pairs");
    }
    ColmapPoint3D p;
    p.point3d_id = reader.Unsigned(*line, 0, kMaxU64 - 1);
    for (int i = 0; i < 3; ++i) p.xyz(i) = reader.Double(*line, 1 + i);
    for (int i = 0; i < 3; ++i) p.rgb[i] = static_cast<uint8_t>(reader.Unsigned(*line, 4 + i, 255));
    p.error = reader.Double(*line, 7);
    for (size_t i = 8; i < line->tokens.size(); i += 2) {
      p.track.push_back({static_cast<uint32_t>(reader.Unsigned(*line, i, kMaxU32)),
                         static_cast<uint32_t>(reader.Unsigned(*line, i + 1, kMaxU32))});
    }
    points.push_back(std::move(p));
  }
  return points;
}

// ---------------------------------------------------------------------------
// Binary.

class ByteWriter {
 public:
  void U8(uint8_t v) { bytes_.push_back(static_cast<char>(v)); }
  void U32(uint32_t v) { Put(v, 4); }
  void I32(int32_t v) { Put(static_cast<uint32_t>(v), 4); }
  void U64(uint64_t v) { Put(v, 8); }
  void F64(double d) {
    uint64_t bits;
    std::memcpy(&bits, &d, sizeof(d));
    Put(bits, 8);
  }
  void CString(const std::string& s) {
    bytes_ += s;
    bytes_.push_back('\0');
  }
  const std::string& bytes() const { return bytes_; }

 private:
  void Put(uint64_t v, int n) {
    for (int i = 0; i < n; ++i) bytes_.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
  }
  std::string bytes_;
};

class ByteReader {
 public:
  explicit ByteReader(const std::string& path) : path_(path), bytes_(ReadFileToString(path)) {}

  uint8_t U8() { return static_cast<uint8_t>(Get(1)); }
  uint32_t U32() { return static_cast<uint32_t>(Get(4)); }
  int32_t I32() { return static_cast<int32_t>(static_cast<uint32_t>(Get(4))); }
  uint64_t U64() { return Get(8); }
  double F64() {
    const uint64_t bits = Get(8);
    double d;
    std::memcpy(&d, &bits, sizeof(d));
    return d;
  }
  std::string CString() {
    const size_t end = bytes_.find('\0', offset_);
    if (end == std::string::npos) Fail("unterminated name");
    std::string s = bytes_.substr(offset_, end - offset_);
    offset_ = end + 1;
    return s;
  }
  // A count of elements of at least `element_bytes` each: bounded by what is
  // left, so a corrupt count cannot make us allocate without limit.
  uint64_t Count(size_t element_bytes) {
    const uint64_t n = U64();
    if (element_bytes > 0 && n > (bytes_.size() - offset_) / element_bytes) {
      Fail("count " + std::to_string(n) + " exceeds the file size");
    }
    return n;
  }
  void ExpectEnd() const {
    if (offset_ != bytes_.size()) Fail("unexpected bytes after the last entry");
  }
  [[noreturn]] void Fail(const std::string& problem) const {
    throw InputError(path_ + ": byte " + std::to_string(offset_) + ": " + problem);
  }

 private:
  uint64_t Get(int n) {
    if (bytes_.size() - offset_ < static_cast<size_t>(n)) Fail("file ends early");
    uint64_t v = 0;
    for (int i = 0; i < n; ++i) {
      v |= static_cast<uint64_t>(static_cast<uint8_t>(bytes_[offset_ + i])) << (8 * i);
    }
    offset_ += n;
    return v;
  }

  std::string path_;
  std::string bytes_;
  size_t offset_ = 0;
};

std::string CamerasBinary(const ColmapModel& model) {
  ByteWriter w;
  w.U64(model.cameras.size());
  for (const ColmapCamera& c : model.cameras) {
    w.U32(c.camera_id);
    w.I32(c.model_id);
    w.U64(c.width);
    w.U64(c.height);
    for (double p : c.params) w.F64(p);
  }
  return w.bytes();
}

std::string ImagesBinary(const ColmapModel& model) {
  ByteWriter w;
  w.U64(model.images.size());
  for (const ColmapImage& image : model.images) {
    w.U32(image.image_id);
    const Eigen::Vector4d q = NormalizedQvec(image.qvec);
    for (int i = 0; i < 4; ++i) w.F64(q(i));
    for (int i = 0; i < 3; ++i) w.F64(image.tvec(i));
    w.U32(image.camera_id);
    w.CString(image.name);
    w.U64(image.points2d.size());
    for (const ColmapPoint2D& p : image.points2d) {
      w.F64(p.xy.x());
      w.F64(p.xy.y());
      w.U64(p.point3d_id);
    }
  }
  return w.bytes();
}

std::string PointsBinary(const ColmapModel& model) {
  ByteWriter w;
  w.U64(model.points3d.size());
  for (const ColmapPoint3D& p : model.points3d) {
    w.U64(p.point3d_id);
    for (int i = 0; i < 3; ++i) w.F64(p.xyz(i));
    for (uint8_t c : p.rgb) w.U8(c);
    w.F64(p.error);
    w.U64(p.track.size());
    for (const ColmapTrackElement& e : p.track) {
      w.U32(e.image_id);
      w.U32(e.point2d_idx);
    }
  }
  return w.bytes();
}

std::vector<ColmapCamera> ReadCamerasBinary(const std::string& path) {
  ByteReader r(path);
  std::vector<ColmapCamera> cameras(r.Count(24));
  for (ColmapCamera& c : cameras) {
    c.camera_id = r.U32();
    c.model_id = r.I32();
    const ColmapCameraModelInfo* model = FindColmapCameraModel(c.model_id);
    if (model == nullptr) r.Fail("unknown camera model id " + std::to_string(c.model_id));
    c.width = r.U64();
    c.height = r.U64();
    for (int i = 0; i < model->num_params; ++i) c.params.push_back(r.F64());
  }
  r.ExpectEnd();
  return cameras;
}

std::vector<ColmapImage> ReadImagesBinary(const std::string& path) {
  ByteReader r(path);
  std::vector<ColmapImage> images(r.Count(73));
  for (ColmapImage& image : images) {
    image.image_id = r.U32();
    for (int i = 0; i < 4; ++i) image.qvec(i) = r.F64();
    for (int i = 0; i < 3; ++i) image.tvec(i) = r.F64();
    image.camera_id = r.U32();
    image.name = r.CString();
    image.points2d.resize(r.Count(24));
    for (ColmapPoint2D& p : image.points2d) {
      p.xy.x() = r.F64();
      p.xy.y() = r.F64();
      p.point3d_id = r.U64();
    }
  }
  r.ExpectEnd();
  return images;
}

std::vector<ColmapPoint3D> ReadPointsBinary(const std::string& path) {
  ByteReader r(path);
  std::vector<ColmapPoint3D> points(r.Count(51));
  for (ColmapPoint3D& p : points) {
    p.point3d_id = r.U64();
    for (int i = 0; i < 3; ++i) p.xyz(i) = r.F64();
    for (uint8_t& c : p.rgb) c = r.U8();
    p.error = r.F64();
    p.track.resize(r.Count(8));
    for (ColmapTrackElement& e : p.track) {
      e.image_id = r.U32();
      e.point2d_idx = r.U32();
    }
  }
  r.ExpectEnd();
  return points;
}

ColmapModel SortedById(ColmapModel model) {
  std::sort(model.cameras.begin(), model.cameras.end(),
            [](const ColmapCamera& a, const ColmapCamera& b) { return a.camera_id < b.camera_id; });
  std::sort(model.images.begin(), model.images.end(),
            [](const ColmapImage& a, const ColmapImage& b) { return a.image_id < b.image_id; });
  std::sort(
      model.points3d.begin(), model.points3d.end(),
      [](const ColmapPoint3D& a, const ColmapPoint3D& b) { return a.point3d_id < b.point3d_id; });
  return model;
}

void CheckValid(const ColmapModel& model) {
  const std::string problem = model.Validate();
  THROW_CHECK_MSG(problem.empty(), problem);
}

// The first problem of the cameras and images, "" when none.
std::string CheckCamerasAndImages(const ColmapModel& model) {
  std::set<uint32_t> camera_ids;
  for (const ColmapCamera& c : model.cameras) {
    const ColmapCameraModelInfo* info = FindColmapCameraModel(c.model_id);
    const std::string what = "camera " + std::to_string(c.camera_id);
    if (info == nullptr) return what + ": unknown model id " + std::to_string(c.model_id);
    if (c.params.size() != static_cast<size_t>(info->num_params)) {
      return what + ": " + info->name + " needs " + std::to_string(info->num_params) +
             " parameters, not " + std::to_string(c.params.size());
    }
    if (c.camera_id == 0 || !camera_ids.insert(c.camera_id).second) {
      return what + ": zero or repeated id";
    }
  }
  std::set<uint32_t> image_ids;
  for (const ColmapImage& image : model.images) {
    const std::string what = "image " + std::to_string(image.image_id);
    if (image.image_id == 0 || !image_ids.insert(image.image_id).second) {
      return what + ": zero or repeated id";
    }
    if (!camera_ids.count(image.camera_id)) {
      return what + ": unknown camera " + std::to_string(image.camera_id);
    }
    if (image.name.empty() ||
        image.name.find_first_of(std::string(" \t\r\n\0", 5)) != std::string::npos) {
      return what + ": name '" + image.name + "' is empty or has whitespace";
    }
  }
  return "";
}

}  // namespace

const ColmapCameraModelInfo* FindColmapCameraModel(int id) {
  for (const ColmapCameraModelInfo& m : kCameraModels) {
    if (m.id == id) return &m;
  }
  return nullptr;
}

const ColmapCameraModelInfo* FindColmapCameraModel(const std::string& name) {
  for (const ColmapCameraModelInfo& m : kCameraModels) {
    if (name == m.name) return &m;
  }
  return nullptr;
}

int64_t ColmapModel::NumObservations() const {
  int64_t n = 0;
  for (const ColmapImage& image : images) {
    for (const ColmapPoint2D& p : image.points2d) n += p.point3d_id != kColmapInvalidPoint3dId;
  }
  return n;
}

std::string ColmapModel::Validate() const {
  const std::string problem = CheckCamerasAndImages(*this);
  if (!problem.empty()) return problem;
  // Every link must exist in both directions: point2D -> point, track -> point2D.
  std::map<uint32_t, const ColmapImage*> image_of;
  for (const ColmapImage& image : images) image_of[image.image_id] = &image;
  std::set<std::tuple<uint64_t, uint32_t, uint32_t>> track_elements;
  for (const ColmapPoint3D& p : points3d) {
    const std::string what = "point " + std::to_string(p.point3d_id);
    if (p.point3d_id == kColmapInvalidPoint3dId) return what + ": invalid id";
    for (const ColmapTrackElement& e : p.track) {
      auto it = image_of.find(e.image_id);
      if (it == image_of.end() || e.point2d_idx >= it->second->points2d.size() ||
          it->second->points2d[e.point2d_idx].point3d_id != p.point3d_id) {
        return what + ": track element (" + std::to_string(e.image_id) + ", " +
               std::to_string(e.point2d_idx) + ") does not link back";
      }
      if (!track_elements.emplace(p.point3d_id, e.image_id, e.point2d_idx).second) {
        return what + ": repeated track element";
      }
    }
  }
  for (const ColmapImage& image : images) {
    for (size_t i = 0; i < image.points2d.size(); ++i) {
      const uint64_t id = image.points2d[i].point3d_id;
      if (id != kColmapInvalidPoint3dId &&
          !track_elements.count({id, image.image_id, static_cast<uint32_t>(i)})) {
        return "image " + std::to_string(image.image_id) + ": point2D " + std::to_string(i) +
               " links to point " + std::to_string(id) + ", whose track does not list it";
      }
    }
  }
  return "";
}

void WriteColmapModelText(const ColmapModel& model, const std::string& dir) {
  CheckValid(model);
  WriteFileAtomically(FilePath(dir, kCamerasName, ".txt"), CamerasText(model));
  WriteFileAtomically(FilePath(dir, kImagesName, ".txt"), ImagesText(model));
  WriteFileAtomically(FilePath(dir, kPointsName, ".txt"), PointsText(model));
}

void WriteColmapModelBinary(const ColmapModel& model, const std::string& dir) {
  CheckValid(model);
  WriteFileAtomically(FilePath(dir, kCamerasName, ".bin"), CamerasBinary(model));
  WriteFileAtomically(FilePath(dir, kImagesName, ".bin"), ImagesBinary(model));
  WriteFileAtomically(FilePath(dir, kPointsName, ".bin"), PointsBinary(model));
}

ColmapModel ReadColmapModelText(const std::string& dir) {
  ColmapModel model;
  model.cameras = ReadCamerasText(FilePath(dir, kCamerasName, ".txt"));
  model.images = ReadImagesText(FilePath(dir, kImagesName, ".txt"));
  model.points3d = ReadPointsText(FilePath(dir, kPointsName, ".txt"));
  return SortedById(std::move(model));
}

ColmapModel ReadColmapModelBinary(const std::string& dir) {
  ColmapModel model;
  model.cameras = ReadCamerasBinary(FilePath(dir, kCamerasName, ".bin"));
  model.images = ReadImagesBinary(FilePath(dir, kImagesName, ".bin"));
  model.points3d = ReadPointsBinary(FilePath(dir, kPointsName, ".bin"));
  return SortedById(std::move(model));
}

ColmapModel ReadColmapModel(const std::string& dir) {
  for (const char* name : {kCamerasName, kImagesName, kPointsName}) {
    if (!IsRegularFile(FilePath(dir, name, ".bin"))) return ReadColmapModelText(dir);
  }
  return ReadColmapModelBinary(dir);
}

}  // namespace slamdb
