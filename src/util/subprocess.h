// Running another program (COLMAP, a previous slamdb build) with its output
// in a log file.
//
// Thread safety: RunLoggedCommand blocks the calling thread until the child
// exits; concurrent calls with different log files are safe.
#pragma once

#include <string>
#include <vector>

namespace slamdb {

// Runs `words` (words[0] the executable's path, the rest its arguments) with
// stdin from /dev/null and stdout and stderr appended to `log_path`, after a
// line "$ WORDS...". Returns when it exits with 0; throws InputError when it
// cannot be started, or naming `what`, how it ended and the log otherwise
// ("WHAT failed (exit code 1); see LOG").
void RunLoggedCommand(const std::vector<std::string>& words, const std::string& log_path,
                      const std::string& what);

}  // namespace slamdb
