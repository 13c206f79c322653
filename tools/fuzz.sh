#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz with clang (ASan + UBSan, own
# build folder) and runs each for FUZZ_SECONDS (default 30) from its seed
# corpus. A crash, leak or sanitizer report fails the script; the input is
# kept as build-fuzz/crash-<target>-* (turn it into a test before fixing).
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH="${FUZZ_SECONDS:-30}"
BUILD=build-fuzz
mkdir -p "$BUILD"
cmake -S . -B "$BUILD" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DSLAMDB_BUILD_TESTS=OFF -DSLAMDB_FUZZ=ON \
  -DSLAMDB_SANITIZE=address,undefined,fuzzer-no-link > "$BUILD/cmake.log"
cmake --build "$BUILD" -j2 --target fuzz_blob fuzz_yaml fuzz_dataset
# The three run at once (30 s of wall time each, on 2 cores about 20 s of
# CPU each: the loop's minute saved for a third of the executions).
pids=()
for target in blob yaml dataset; do
  corpus="$BUILD/corpus-$target"
  mkdir -p "$corpus"
  cp -n tests/fuzz/corpus/"$target"/* "$corpus"/
  "$BUILD/tests/fuzz/fuzz_$target" -max_total_time="$SECONDS_EACH" -print_final_stats=1 \
    -artifact_prefix="$BUILD/crash-$target-" "$corpus" > "$BUILD/fuzz-$target.log" 2>&1 &
  pids+=($!)
done
failed=0
for i in 0 1 2; do
  target=$(echo blob yaml dataset | cut -d' ' -f$((i + 1)))
  status=0
  wait "${pids[$i]}" || status=$?
  echo "fuzz_$target: ${SECONDS_EACH} s, exit $status"
  tail -n 12 "$BUILD/fuzz-$target.log"
  [ "$status" -eq 0 ] || failed=1
done
[ "$failed" -eq 0 ] || { echo "fuzz: a target failed (its log above)"; exit 1; }
echo "fuzz: no crash"
