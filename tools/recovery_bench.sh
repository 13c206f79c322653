#!/usr/bin/env bash
# Recovery benchmark: makes the recovery paper's failure classes on a real
# sequence with slamdb_perturb and runs slamdb_run on each, with and without
# the recovery worker (sequential mode, so both runs see identical frames),
# then prints one table. Needs a built tree (build/).
#
#   bash tools/recovery_bench.sh [--seq DIR] [--work DIR] [--cases LIST] [--bin DIR] [--seed S]
#                                [--late-frame N] [--config FILE]
#
# --seq    sequence to perturb (default ../shared/data/vamr_desk)
# --work   folder for the perturbed sequences and the runs (default a temp
#          folder, removed at the end); a perturbed sequence is reused when
#          its perturbations.json holds the case's spec, else made again.
# --cases  comma-separated subset of: plain,standby,rotation,blur,dark,noise,
#          occlusion,object,late (default all but noise and late)
# --bin    folder of the slamdb_run and slamdb_perturb binaries (build/tools)
# --seed   slamdb_perturb's seed (default 0): it draws the standby jitter and
#          the moving object's texture and the noise of dark and noise
#          (rotation, blur, occlusion are fixed)
# --late-frame  the late case: the unperturbed sequence with no map before
#          this frame (tracking.initialize_from_frame; default 142, where
#          ORB-SLAM3 first initializes vamr_desk). With plain and late both
#          in --cases, a last line compares the frames before N as late's
#          recovery registered them with the same frames as plain tracked
#          them forward (slamdb_eval --frames 0:N-1 on each run): recovered
#          frames against tracked ones of equal difficulty.
# --config parameters (YAML) for every run of every case but late (which
#          has its own); e.g. recovery.insert_keyframes: true
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seq=$root/../shared/data/vamr_desk
work=""
cases=plain,standby,rotation,blur,dark,occlusion,object
bin=$root/build/tools
seed=0
late_frame=142
user_config=""
while [ $# -gt 0 ]; do
  case "$1" in
    --seq) seq=$2; shift 2 ;;
    --work) work=$2; shift 2 ;;
    --cases) cases=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --late-frame) late_frame=$2; shift 2 ;;
    --config) user_config=$2; shift 2 ;;
    *) echo "recovery_bench.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
[ -f "$seq/rgb.txt" ] || { echo "recovery_bench.sh: $seq: no rgb.txt" >&2; exit 1; }
compare_late=false
case ",$cases," in *,plain,*) case ",$cases," in *,late,*) compare_late=true ;; esac ;; esac
tools="slamdb_run slamdb_perturb"
$compare_late && tools="$tools slamdb_eval"
for t in $tools; do
  [ -x "$bin/$t" ] || { echo "recovery_bench.sh: $bin/$t: not built" >&2; exit 1; }
done
if [ -n "$user_config" ]; then
  [ -f "$user_config" ] || { echo "recovery_bench.sh: $user_config: no such file" >&2; exit 1; }
  case ",$cases," in
    *,late,*) echo "recovery_bench.sh: --config cannot be combined with the late case (it has its own)" >&2; exit 2 ;;
  esac
fi
if [ -z "$work" ]; then work=$(mktemp -d); trap 'rm -rf "$work"' EXIT; fi
mkdir -p "$work"

# Perturbation of each case (slamdb_perturb --spec; frames at 30 fps).
spec() {
  case "$1" in
    standby) echo "standby:0:60" ;;            # 2 s standing (with jitter) first
    rotation) echo "rotation:0:45:15" ;;       # 1.5 s of pure rotation first
    blur) echo "blur:300:45:12" ;;             # 1.5 s strongly blurred mid-sequence
    dark) echo "dark:300:45:0.03" ;;           # 1.5 s at 3% of the brightness (8% loses no frame)
    noise) echo "noise:300:45:40" ;;           # 1.5 s of strong sensor noise
    occlusion) echo "occlusion:300:60:0.97" ;; # 2 s, 97% of the view covered
    object) echo "object:300:90:0.6" ;;        # 3 s of a large moving textured object
  esac
}

name=$(basename "$seq")
# rec_ms, rec_max: recovered non-keyframes; kf_ms, kf_max: recovery
# keyframes, registration and local mapping (n/a: none was made).
printf '%-10s %-8s %6s %7s %7s %9s %9s %9s %9s %5s %7s %7s %8s %8s %8s %8s\n' \
  case recovery frames online overall ate_all_m ate_trk_m ate_rec_m rpe_m kfs points track_ms \
  rec_ms rec_max kf_ms kf_max
for c in ${cases//,/ }; do
  config=()
  [ -n "$user_config" ] && config=(--config "$user_config")
  if [ "$c" = plain ]; then
    s=$seq
  elif [ "$c" = late ]; then
    s=$seq
    printf 'tracking:\n  initialize_from_frame: %d\n' "$late_frame" > "$work/late.yaml"
    config=(--config "$work/late.yaml")
  else
    s=$work/${name}_$c
    # Reuse a perturbed sequence only if it was made with this case's spec.
    if ! grep -qF "\"$(spec "$c")\"" "$s/perturbations.json" 2>/dev/null ||
       ! grep -qF "\"seed\": $seed," "$s/perturbations.json"; then
      "$bin/slamdb_perturb" --in "$seq" --out "$s" --spec "$(spec "$c")" --seed "$seed" \
        --overwrite > /dev/null
    fi
  fi
  for mode in on off; do
    flags=""; [ "$mode" = off ] && flags=--no-recovery
    out=$work/${c}_$mode
    "$bin/slamdb_run" --dataset "$s" --gt "$s/groundtruth.txt" --db "$out.db" --sequential \
      --overwrite --summary-json "$out.json" "${config[@]}" $flags > "$out.log"
    python3 - "$c" "$mode" "$out.json" <<'PY'
import json, sys
c, mode, path = sys.argv[1:]
s = json.load(open(path))
def f(k, fmt):
    v = s.get(k)
    return 'n/a' if v is None else fmt % v
rec = bool(s.get('recovery_frames'))
kf = bool(s.get('recovery_keyframes'))
print('%-10s %-8s %6d %7s %7s %9s %9s %9s %9s %5d %7d %7s %8s %8s %8s %8s' % (
    c, mode, s['frames'], f('online_tcr', '%.3f'), f('overall_tcr', '%.3f'),
    f('ate_rmse_m', '%.4f'), f('ate_tracked_rmse_m', '%.4f'),
    f('ate_recovered_rmse_m', '%.4f'), f('rpe_trans_rmse_m', '%.4f'),
    s['keyframes'], s['map_points'], f('mean_track_ms', '%.1f'),
    f('mean_recover_non_keyframe_ms', '%.2f') if rec else 'n/a',
    f('max_recover_non_keyframe_ms', '%.2f') if rec else 'n/a',
    f('mean_recover_keyframe_ms', '%.1f') if kf else 'n/a',
    f('max_recover_keyframe_ms', '%.1f') if kf else 'n/a'))
PY
  done
done

if $compare_late; then
  last=$((late_frame - 1))
  range_ate() {
    "$bin/slamdb_eval" --gt "$2" --db "$1" --frames "0:$last" --json |
      python3 -c 'import json, sys; v = json.load(sys.stdin)["ate_frame_range_rmse_m"]; print("n/a" if v is None else "%.4f" % v)'
  }
  rec=$(range_ate "$work/late_on.db" "$seq/groundtruth.txt")
  fwd=$(range_ate "$work/plain_on.db" "$seq/groundtruth.txt")
  echo "frames 0-$last: ATE $rec m as recovered (late, on), $fwd m as tracked forward (plain, on)"
fi
