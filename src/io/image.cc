#include "io/image.h"

#include <fstream>
#include <iterator>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "util/output_path.h"

namespace slamdb {

namespace {

// libjpeg decodes a truncated JPEG with only a warning (the missing rows come
// out grey), so truncation is detected from the markers: the end-of-image
// marker FF D9 must follow the last start-of-scan marker FF DA. Neither
// appears inside entropy-coded data (an FF there is followed by 00 or a
// restart marker D0-D7).
bool JpegLooksComplete(const std::vector<uchar>& bytes) {
  size_t last_sos = std::string::npos;
  for (size_t i = 0; i + 1 < bytes.size(); ++i) {
    if (bytes[i] == 0xFF && bytes[i + 1] == 0xDA) last_sos = i;
  }
  if (last_sos == std::string::npos) return false;
  for (size_t i = last_sos + 2; i + 1 < bytes.size(); ++i) {
    if (bytes[i] == 0xFF && bytes[i + 1] == 0xD9) return true;
  }
  return false;
}

bool Fail(const std::string& reason, std::string* error) {
  if (error != nullptr) *error = reason;
  return false;
}

}  // namespace

bool ReadGreyImage(const std::string& path, cv::Mat* grey, std::string* error) {
  if (!PathExists(path)) return Fail("no such file", error);
  if (IsDirectory(path)) return Fail("is a folder, not an image", error);
  std::vector<uchar> bytes;
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) return Fail("cannot be opened", error);
    bytes.assign(std::istreambuf_iterator<char>(in),
                 std::istreambuf_iterator<char>());
    if (in.bad()) return Fail("read error", error);
  }
  if (bytes.empty()) return Fail("empty file (0 bytes)", error);
  const bool is_jpeg =
      bytes.size() >= 2 && bytes[0] == 0xFF && bytes[1] == 0xD8;
  if (is_jpeg && !JpegLooksComplete(bytes)) {
    return Fail("truncated JPEG (no end-of-image marker)", error);
  }

  cv::Mat image;
  try {
    image = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    return Fail(std::string("cannot decode: ") + e.what(), error);
  }
  if (image.empty()) {
    return Fail("cannot decode (not an image, or truncated or corrupt)", error);
  }

  cv::Mat depth8;
  switch (image.depth()) {
    case CV_8U:
      depth8 = image;
      break;
    case CV_16U:
      image.convertTo(depth8, CV_8U, 1.0 / 256.0);
      break;
    default:
      return Fail("unsupported pixel type (only 8- and 16-bit images)", error);
  }
  switch (depth8.channels()) {
    case 1:
      *grey = depth8;
      break;
    case 3:
      cv::cvtColor(depth8, *grey, cv::COLOR_BGR2GRAY);
      break;
    case 4:
      cv::cvtColor(depth8, *grey, cv::COLOR_BGRA2GRAY);
      break;
    default:
      return Fail("unsupported number of channels (" +
                      std::to_string(depth8.channels()) + ")",
                  error);
  }
  if (error != nullptr) error->clear();
  return true;
}

}  // namespace slamdb
