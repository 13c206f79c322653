# Integration tests: whole tools on synthetic and real (../shared/data) data,
# one file per area.
include(db.cmake)
include(eval.cmake)
include(io.cmake)
include(synth.cmake)
include(run.cmake)
include(bench.cmake)
include(crash.cmake)
include(bad_input.cmake)
include(export.cmake)
include(report.cmake)
include(colmap_check.cmake)
include(calibrate.cmake)
