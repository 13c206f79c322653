#!/usr/bin/env bash
# The README's demo: installs the Debian packages, builds, and runs the main
# job on the shipped sample sequence data/synth_room, printing its summary.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install_deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j2
seq=data/synth_room
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "== ORB features and database write cost per frame ($seq)"
build/tools/slamdb_db_bench --dataset "$seq" --frames 60
echo "== A perturbed copy: standby before the start, a blurred run"
build/tools/slamdb_perturb --in "$seq" --out "$out/perturbed" \
  --spec standby:0:30 --spec blur:80:15
echo "== Evaluation of the ground truth against itself (ATE 0, scale 1)"
build/tools/slamdb_eval --gt "$seq/groundtruth.txt" --trajectory "$seq/groundtruth.txt"
