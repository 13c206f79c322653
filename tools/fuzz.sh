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
for target in blob yaml dataset; do
  corpus="$BUILD/corpus-$target"
  mkdir -p "$corpus"
  cp -n tests/fuzz/corpus/"$target"/* "$corpus"/
  echo "fuzz_$target: ${SECONDS_EACH} s"
  "$BUILD/tests/fuzz/fuzz_$target" -max_total_time="$SECONDS_EACH" -print_final_stats=1 \
    -artifact_prefix="$BUILD/crash-$target-" "$corpus" 2>&1 | tail -n 12
  test "${PIPESTATUS[0]}" -eq 0
done
echo "fuzz: no crash"
