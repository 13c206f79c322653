# slamdb default parameters.
#
# `slamdb_* --config FILE` reads a file of this shape; every key is optional
# and a missing key keeps the default shown here. Unknown keys, non-numeric or
# out-of-range values are errors naming the file and line. The effective
# configuration of a run is stored in its database (runs.config_yaml).
# A test checks that this file equals the compiled-in defaults.

features:
  # ORB features wanted per frame over the whole pyramid (ORB-SLAM: 1000-2000).
  num_features: 1500
  # Pyramid levels; level l is the image scaled down by scale_factor^l.
  num_levels: 8
  # Scale between consecutive pyramid levels (> 1).
  scale_factor: 1.2
  # FAST threshold tried first in every cell of the image ...
  fast_threshold: 20
  # ... and the lower one tried again in a cell that gave no corner.
  min_fast_threshold: 7
  # No keypoint closer than this to a level's border (pixels, >= 19).
  edge_threshold: 19
  # FAST runs in square cells of about this size (pixels).
  cell_size: 30

database:
  # Jobs the writer queue holds before the SLAM thread has to wait.
  max_queue_jobs: 256
  # A commit every this many frames ...
  batch_frames: 10
  # ... or when the open batch is this old (milliseconds), whichever is first.
  # A crash loses at most the uncommitted batch.
  batch_ms: 200
