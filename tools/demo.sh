#!/usr/bin/env bash
# The README's demo: installs the Debian packages, builds, and runs slamdb_run
# on the shipped sample sequence data/synth_room, printing its summary.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install_deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j2
seq=data/synth_room
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
build/tools/slamdb_run --dataset "$seq" --gt "$seq/groundtruth.txt" --db "$out/run.db" \
  --trajectory "$out/trajectory.txt"
echo "== frames per status and reason (sqlite3 $out/run.db)"
sqlite3 -header -column "$out/run.db" \
  "SELECT status, coalesce(reason, '') AS reason, count(*) AS frames FROM frames GROUP BY status, reason;"
