#!/usr/bin/env bash
# The README's demo: installs the packages building needs (not the test
# tools), builds the tools only (tests off, in build-demo/), runs slamdb_run on
# the shipped sample data/synth_room and makes its report. The outputs stay in
# OUT (default demo_output/): the database, the trajectory, the summary JSON
# and the HTML report; their paths and three SQL queries are printed last.
#   bash tools/demo.sh [OUT]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-demo_output}
bash tools/install_deps.sh --build
cmake -S . -B build-demo -DCMAKE_BUILD_TYPE=Release -DSLAMDB_BUILD_TESTS=OFF > /dev/null
cmake --build build-demo -j2 --target slamdb_run_tool slamdb_report_tool
seq=data/synth_room
mkdir -p "$out"
build-demo/tools/slamdb_run --dataset "$seq" --gt "$seq/groundtruth.txt" --db "$out/run.db" \
  --trajectory "$out/trajectory.txt" --summary-json "$out/summary.json" --overwrite
build-demo/tools/slamdb_report --db "$out/run.db" --gt "$seq/groundtruth.txt" \
  --out "$out/report.html" --overwrite
cat <<END

== outputs
database     $out/run.db
trajectory   $out/trajectory.txt (TUM format; keyframes in $out/trajectory_keyframes.txt)
summary      $out/summary.json
report       $out/report.html (open it in a browser)

== three queries to paste
sqlite3 -header -column $out/run.db "SELECT status, coalesce(reason, '') AS reason, count(*) AS frames FROM frames GROUP BY status, reason;"
sqlite3 -header -column $out/run.db "SELECT frame_id, timestamp, status, reason FROM frames WHERE status != 'tracked' LIMIT 10;"
sqlite3 -header -column $out/run.db "SELECT type, count(*) AS events FROM events GROUP BY type;"
END
