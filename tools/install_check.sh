#!/usr/bin/env bash
# Installs BUILD_DIR into a fresh prefix and runs the installed slamdb_run on
# the installed sample, from another folder: the ctest test install_works.
#   bash tools/install_check.sh BUILD_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
prefix=$(mktemp -d)
trap 'rm -rf "$prefix"' EXIT
cmake --install "$build" --prefix "$prefix" > "$prefix/install.log"
share="$prefix/share/slamdb"
for f in bin/slamdb_run bin/slamdb_report bin/slamdb_export_colmap share/slamdb/schema/slamdb.sql \
         share/slamdb/config/slamdb.yaml share/slamdb/docs/tools_reference.md \
         share/slamdb/data/synth_room/rgb.txt; do
  [ -e "$prefix/$f" ] || { echo "install_check: $f was not installed"; exit 1; }
done
cd "$prefix"
bin/slamdb_run --dataset "$share/data/synth_room" --db run.db --config "$share/config/slamdb.yaml" \
  --max-frames 30 --sequential > run.log 2>&1 || { cat run.log; exit 1; }
frames=$(sqlite3 run.db "SELECT count(*) FROM frames")
[ "$frames" = 30 ] || { echo "install_check: $frames frames in the database, not 30"; exit 1; }
echo "install_check: installed into a prefix; the installed slamdb_run made a database of 30 frames"
