// Image file reading. Unreadable images are an expected failure in a run (the
// frame gets status lost, reason unreadable_image), so this returns false with
// a reason rather than throwing.
#pragma once

#include <string>

#include <opencv2/core.hpp>

namespace slamdb {

// Reads `path` as 8-bit grey (colour converted). False with `error` set
// (e.g. "cannot decode", "no such file") when it cannot.
bool ReadGreyImage(const std::string& path, cv::Mat* grey, std::string* error);

}  // namespace slamdb
