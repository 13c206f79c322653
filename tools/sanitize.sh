#!/usr/bin/env bash
# The test suite under sanitizers, each build in its own folder:
#   build-asan  everything with AddressSanitizer + UndefinedBehaviorSanitizer
#               (-O1); the ctest suite runs on it, tools included, and any
#               report (leaks too) fails the test that triggered it. Left out
#               unless SLAMDB_ASAN_ALL=1: eight runs over long stretches of
#               real sequences, the sample re-render, the two runs of a
#               1,000-frame synthetic room with a merge (its code runs under
#               ASan in LoopDetectionTest and TrackerTest) and the self-calibration
#               of a wrong camera (one global BA, 100 s under ASan; the unit
#               tests of RefineIntrinsics run the same code): the slowest under
#               ASan (the whole suite took 23.5 min of ctest here); the
#               shorter real-data tests kept here run the same code (crash,
#               report, bad input, map reuse, recovery); and their bounds are
#               for the Release build's floating point (vamr_desk ATE 2.03 cm
#               in Release, 2.53 cm in this -O1 build);
#   build-tsan  slamdb_run, global_ba_test, util_test's and mapping_test's thread tests with
#               ThreadSanitizer, built by clang (whose
#               -Wthread-safety checks the lock annotations); a threaded run (tracking,
#               local mapping, recovery worker and database writer in their
#               own threads) on the first SLAMDB_TSAN_FRAMES (default 300)
#               frames of ../shared/data/vamr_desk, skipped when it is absent.
# Called by tools/test.sh after the plain build's tests; SANITIZE=asan or
# SANITIZE=tsan runs one part only.
set -euo pipefail
cd "$(dirname "$0")/.."
PART="${SANITIZE:-all}"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$PWD/tools/tsan.supp"

if [ "$PART" = all ] || [ "$PART" = asan ]; then
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" \
    -DSLAMDB_SANITIZE=address,undefined > /dev/null
  cmake --build build-asan -j2
  long='^(RunToolTest\.(VamrDeskInitializesEarlyAndTracksAccurately|KittiIsTrackedThroughout|KittiWithAMovingObjectIsTrackedThroughout)'
  long+='|DataSample\.ShippedSequenceIsWhatSlamdbSynthRenders'
  long+='|MapMergeTest\.TheSecondMapIsMergedIntoTheFirstWhenTheCameraComesBack'
  long+='|MapReuseTest\.LocalizesALaterStretchInTheMapOfAnEarlierRun'
  long+='|LoopClosingTest\.ADriftingLoopIsClosedAndTheAteFallsByHalf'
  long+='|CrashTest\.ResumedRunMatchesAnUninterruptedOne'
  long+='|ColmapCheckToolTest\.(KittiPrefix|VamrPrefix).*'
  long+='|CalibrateToolTest\.(KittiCameraRefinedOnTheFirstHalfHoldsOnTheSecond|WrongCameraIsRefinedToTheRenderedOne|AGuessedCameraTakesCalibrationFramesAlone)'
  # Also left out: tests whose code another test kept here runs under ASan
  # too (in parentheses), and the runs of colmap and chromium, which are
  # not instrumented (433 of the 1,300 s of ASan ctest here).
  long+='|VideoTest\.AVideoWithoutCalibrationGetsARunAReportAndAColmapExport'  # (AVideoOfARealSequence...)
  long+='|FisheyeTest\.ARealSequenceSeenThroughAFisheyeTracksAsTheOriginal'  # (camera, scene tests)
  long+='|ReportToolTest\.ABReportOfARotatedSampleHasEvalsFiguresAndRendersInChromium'  # (ABReportOfAnOccluded...)
  long+='|RunToolTest\.RecoveryPoliciesInThreadedMode'  # (the TSan run below, threaded with recovery keyframes)
  long+='|RunToolTest\.NovelRecoveredFramesBecomeKeyframesWhenAsked'  # (RecoverToolMakesKeyframesWhenAsked)
  long+='|PlaceRecognitionRealTest\.NeighbouringViewsOfVamrDeskAreRecognized'  # (...OfKittiAreRecognized)
  long+='|SynthToolsTest\.SynthWritesASequenceThatOpenDatasetReadsBack'  # (PerturbedSynthGroundTruth...)
  long+='|ExportColmapTest\.SampleRunRoundTripsThroughColmap'  # (the export's unit tests)
  long+='|MatrixToolTest\.(KittiObjectCell|BlurredSampleGivesEachRunsOwnFigures)'  # (...TheSameBuildAsBaselineIsNotWorse)
  long+='|RunToolTest\.RecoverToolRecoversAFinishedRunFromItsRows'  # (RecoverToolMakesKeyframesWhenAsked)
  long+='|BenchToolTest\.BaselineBuildRunsTheSameAndIsCompared'  # (ComparesRecoveryOnAndOff...)
  long+='|RunToolTest\.SequentialModeIsDeterministic)$'  # (SyntheticSampleIsTracked..., twice over)
  if [ "${SLAMDB_ASAN_ALL:-0}" = 1 ]; then long='^$'; fi
  ctest --test-dir build-asan --output-on-failure -j2 --timeout 1800 -E "$long"
  echo "asan+ubsan: the test suite passed"
fi

if [ "$PART" = all ] || [ "$PART" = tsan ]; then
  # clang: its -Wthread-safety checks the lock annotations of every file the
  # tool is built from (CMakeLists.txt turns it on for clang).
  cmake -S . -B build-tsan -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" -DSLAMDB_SANITIZE=thread -DSLAMDB_BUILD_TESTS=ON > /dev/null
  cmake --build build-tsan -j2 --target slamdb_run_tool global_ba_test util_test mapping_test
  out=$(mktemp -d)
  trap 'rm -rf "$out"' EXIT
  # The global BA's own thread and the place recognition thread (a loop or
  # merge starts the first; the run below has none): their tests start,
  # replace and cancel jobs, and recognize on snapshots the test changes on.
  if ! { build-tsan/src/mapping/global_ba_test &&
          build-tsan/src/util/util_test --gtest_filter='BackgroundTask.*:OrderedWorker.*' &&
          build-tsan/src/mapping/mapping_test --gtest_filter='LoopDetectionTest.TheWorkerThread*'; } \
        > "$out/gba.log" 2>&1; then
    cat "$out/gba.log"
    echo "tsan: global_ba_test, util_test's or mapping_test's thread tests failed (report above)"
    exit 1
  fi
  echo "tsan: global_ba_test and the thread tests of util_test and mapping_test passed"
  seq=../shared/data/vamr_desk
  if [ ! -d "$seq" ]; then
    echo "tsan: $seq is absent, threaded run skipped"
    exit 0
  fi
  # Threaded (no --sequential), recovery on with its keyframes (handed to
  # local mapping, one per live frame); the run must end normally and TSan
  # must report nothing.
  printf 'recovery:\n  insert_keyframes: true\n' > "$out/config.yaml"
  if ! build-tsan/tools/slamdb_run --dataset "$seq" --db "$out/run.db" \
      --config "$out/config.yaml" --max-frames "${SLAMDB_TSAN_FRAMES:-300}" \
      --gt "$seq/groundtruth.txt" > "$out/log" 2>&1; then
    cat "$out/log"
    echo "tsan: the threaded run failed (report above)"
    exit 1
  fi
  tail -n 12 "$out/log"
  echo "tsan: threaded run on $seq passed"
fi
