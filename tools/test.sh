#!/usr/bin/env bash
# The README's test command: installs the Debian packages, builds (Release,
# -j2) and runs the whole test suite with ctest, then each libFuzzer target
# for 30 s (tools/fuzz.sh, clang, its own build folder), then the suite
# under AddressSanitizer + UBSan and a threaded run under ThreadSanitizer
# (tools/sanitize.sh, their own build folders).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install_deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j2
ctest --test-dir build --output-on-failure -j2 --timeout 900
bash tools/fuzz.sh
bash tools/sanitize.sh
