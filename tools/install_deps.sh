#!/usr/bin/env bash
# Installs exactly the Debian 12 packages slamdb needs to build, test and run.
# Idempotent: apt-get install -y on already-installed packages is a no-op.
set -euo pipefail
SUDO=""
if [ "$(id -u)" != "0" ]; then SUDO="sudo"; fi
APT_OPTS=(-y -o DPkg::Lock::Timeout=600 --no-install-recommends)
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get -o DPkg::Lock::Timeout=600 update
$SUDO apt-get install "${APT_OPTS[@]}" \
  build-essential cmake pkg-config git \
  libopencv-dev libeigen3-dev libceres-dev libsuitesparse-dev \
  libsqlite3-dev sqlite3 \
  libgtest-dev libgmock-dev \
  colmap chromium clang libclang-rt-14-dev
