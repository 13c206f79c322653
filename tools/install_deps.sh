#!/usr/bin/env bash
# Installs the Debian 12 packages slamdb needs to build, test and run, and
# skips apt altogether when every one of them is installed already.
#   bash tools/install_deps.sh          everything the test command uses
#   bash tools/install_deps.sh --build  only what building and running the
#                                       tools needs (the demo)
set -euo pipefail
BUILD_PACKAGES=(
  build-essential cmake pkg-config git ccache
  libopencv-dev libeigen3-dev libceres-dev libsuitesparse-dev
  libsqlite3-dev sqlite3 libcli11-dev libyaml-cpp-dev
)
# The tests: GoogleTest, the real colmap and chromium the external tests run,
# clang and its sanitizer runtimes for tools/fuzz.sh.
TEST_PACKAGES=(libgtest-dev libgmock-dev colmap chromium clang libclang-rt-14-dev)
case "${1:-}" in
  "") PACKAGES=("${BUILD_PACKAGES[@]}" "${TEST_PACKAGES[@]}") ;;
  --build) PACKAGES=("${BUILD_PACKAGES[@]}") ;;
  *) echo "usage: $0 [--build]" >&2; exit 2 ;;
esac

missing=()
for p in "${PACKAGES[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [ "$status" = "install ok installed" ] || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PACKAGES[@]} packages are installed, apt skipped"
  exit 0
fi
echo "install_deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" != "0" ]; then SUDO="sudo"; fi
APT_OPTS=(-y -o DPkg::Lock::Timeout=600 --no-install-recommends)
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get -o DPkg::Lock::Timeout=600 update
$SUDO apt-get install "${APT_OPTS[@]}" "${PACKAGES[@]}"
