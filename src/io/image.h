// Image file reading. Unreadable images are an expected failure in a run (the
// frame gets status lost, reason unreadable_image), so this returns false with
// a reason rather than throwing.
#pragma once

#include <string>

#include <opencv2/core.hpp>

namespace slamdb {

// Reads `path` as 8-bit grey: colour (BGR, BGRA) converted, 16-bit scaled
// by 1/256. False with `error` set (e.g. "no such file", "empty file (0
// bytes)", "cannot decode ...", "truncated JPEG ...") when it cannot; a
// truncated JPEG, which the decoder would fill with grey rows, is detected
// from its markers. Thread-safe.
bool ReadGreyImage(const std::string& path, cv::Mat* grey, std::string* error);

}  // namespace slamdb
