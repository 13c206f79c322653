#!/usr/bin/env bash
# Moving-object benchmark: a textured object crossing the view (slamdb_perturb
# object:FIRST:LENGTH:SIZE) at several places of a real sequence and with
# several textures (seeds), one slamdb_run each; prints one line per run:
# online TCR, maps at the end, ATE under one Sim(3) over all maps, and the
# window-scale max/min. Needs a built tree (build/).
#
#   bash tools/moving_object_bench.sh [--seq DIR] [--firsts LIST] [--seeds LIST]
#        [--length N] [--size S] [--mode sequential|threaded|realtime]
#        [--bin DIR] [--work DIR] [--config FILE]
#
# --seq     sequence (default ../shared/data/kitti00_200)
# --firsts  comma-separated first frames of the object (default 20,50,80,110,150)
# --seeds   comma-separated seeds: the object's texture (default 0,1)
# --length  frames the object takes to cross the view (default 30)
# --size    object side as a share of the image width (default 0.35)
# --mode    slamdb_run mode (default sequential; threaded runs vary run to run)
# --bin     folder of slamdb_run and slamdb_perturb (default build/tools)
# --work    folder for the perturbed sequences and runs (default a temp
#           folder, removed at the end)
# --config  parameters (YAML) for every run
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seq=$root/../shared/data/kitti00_200
firsts=20,50,80,110,150
seeds=0,1
length=30
size=0.35
mode=sequential
bin=$root/build/tools
work=""
config=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seq) seq=$2; shift 2 ;;
    --firsts) firsts=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --length) length=$2; shift 2 ;;
    --size) size=$2; shift 2 ;;
    --mode) mode=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    --work) work=$2; shift 2 ;;
    --config)
      [ -f "$2" ] || { echo "moving_object_bench.sh: $2: no such file" >&2; exit 1; }
      config=(--config "$2"); shift 2 ;;
    *) echo "moving_object_bench.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
[ -f "$seq/rgb.txt" ] || { echo "moving_object_bench.sh: $seq: no rgb.txt" >&2; exit 1; }
for t in slamdb_run slamdb_perturb; do
  [ -x "$bin/$t" ] || { echo "moving_object_bench.sh: $bin/$t: not built" >&2; exit 1; }
done
case "$mode" in
  sequential) flags=(--sequential) ;;
  threaded) flags=() ;;
  realtime) flags=(--realtime) ;;
  *) echo "moving_object_bench.sh: --mode must be sequential, threaded or realtime" >&2; exit 2 ;;
esac
if [ -z "$work" ]; then work=$(mktemp -d); trap 'rm -rf "$work"' EXIT; fi
mkdir -p "$work"

# A field of the flat --summary-json object, numbers with $3 decimals.
field() {
  local v
  v=$(sed -n "s/.*\"$2\": *\([^,}]*\).*/\1/p" "$1")
  if [[ $v =~ ^[0-9.eE+-]+$ ]]; then printf "%.${3}f" "$v"; else printf '%s' "$v"; fi
}

printf '%-6s %-5s %-10s %8s %5s %11s %12s\n' first seed mode online maps ate_global_m window_ratio
for first in ${firsts//,/ }; do
  for seed in ${seeds//,/ }; do
    s=$work/object_${first}_$seed
    "$bin/slamdb_perturb" --in "$seq" --out "$s" --overwrite --seed "$seed" \
      --spec "object:$first:$length:$size" > /dev/null
    out=$work/run_${first}_$seed
    "$bin/slamdb_run" --dataset "$s" --gt "$s/groundtruth.txt" --db "$out.db" --overwrite \
      --summary-json "$out.json" "${flags[@]}" "${config[@]}" > "$out.log"
    printf '%-6s %-5s %-10s %8s %5s %11s %12s\n' "$first" "$seed" "$mode" \
      "$(field "$out.json" online_tcr 3)" "$(field "$out.json" maps 0)" \
      "$(field "$out.json" ate_global_rmse_m 3)" "$(field "$out.json" window_scale_ratio 2)"
  done
done
