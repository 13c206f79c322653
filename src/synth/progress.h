// Progress reporting for the sequence writers. The callback is called after
// each frame with (frames done, total). It may throw to abort (a tool does on
// Ctrl-C); the writers then leave no output behind.
#pragma once

#include <functional>

namespace slamdb {

using ProgressCallback = std::function<void(int done, int total)>;

}  // namespace slamdb
