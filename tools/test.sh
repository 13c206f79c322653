#!/usr/bin/env bash
# The README's test command.
#   bash tools/test.sh          the full suite (what CI runs): installs the
#       Debian packages (skipped when all are there), builds (Release, -j2,
#       through ccache), runs every ctest test, then each libFuzzer target for
#       30 s (tools/fuzz.sh, clang, its own build folder), then the suite
#       under AddressSanitizer + UBSan and a threaded run under
#       ThreadSanitizer (tools/sanitize.sh, their own build folders).
#   bash tools/test.sh --quick  the inner loop: the Release build and the
#       tests labelled unit (ctest -L unit; no tool runs but --help, a few minutes).
# Test labels: unit, integration, real_data (reads ../shared/data),
# external (runs colmap or chromium); `ctest --test-dir build -L LABEL`.
set -euo pipefail
cd "$(dirname "$0")/.."
QUICK=0
case "${1:-}" in
  "") ;;
  --quick) QUICK=1 ;;
  *) echo "usage: $0 [--quick]" >&2; exit 2 ;;
esac
start=$SECONDS
stamp() { echo "test.sh: $1 at $(( (SECONDS - start) / 60 )) min $(( (SECONDS - start) % 60 )) s"; }

bash tools/install_deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j2
stamp "Release build done"
if [ "$QUICK" = 1 ]; then
  ctest --test-dir build --output-on-failure -j2 --timeout 900 -L unit
  stamp "unit tests done"
  exit 0
fi
ctest --test-dir build --output-on-failure -j2 --timeout 900
stamp "Release suite done"
bash tools/fuzz.sh
stamp "fuzzing done"
bash tools/sanitize.sh
stamp "sanitizer runs done"
if command -v ccache > /dev/null; then ccache -s | grep -E "Hits|Misses" || true; fi
