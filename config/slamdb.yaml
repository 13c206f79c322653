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
  # A map point that bundle adjustment moved by at most this much (map units;
  # the first map has median depth 1) from its written position is written
  # later (with the next larger move, event, flush or the end of the run), so
  # a crash leaves every point within this of its latest position. 0 writes
  # every move.
  point_move_threshold: 0.01

tracking:
  # A frame is tracked when local-map tracking keeps at least this many
  # inlier matches (ORB-SLAM: 30) ...
  min_inliers: 30
  # ... or this many within a second after a relocalization (ORB-SLAM: 50).
  min_inliers_after_relocalization: 50
  # When the motion model and the reference keyframe (or then the local
  # map) give too few inliers, the local map is searched once more around
  # the constant-velocity prediction, with this many times the usual radius
  # and then the usual one (0: off; a frame is lost at once) ...
  predicted_pose_radius_factor: 3.0
  # ... and the frame is tracked with this many inliers (<= min_inliers;
  # ORB-SLAM3: 15 where its IMU predicts the pose). With fewer than
  # min_inliers it becomes a keyframe when one may be made: a moving object
  # over a third of a KITTI view leaves 15-30 inliers for 10-20 frames.
  min_inliers_from_prediction: 15
  # ... and at least this share of the local-map points predicted in view
  # (KITTI's occluded frames keep 15-19%; chance matches after a jump to an
  # unseen place about 2%).
  predicted_pose_min_visible_share: 0.05
  # A map with fewer keyframes than this is given up when tracking fails, and
  # a new initialization starts at once (ORB-SLAM resets such a map).
  min_keyframes_to_keep_map: 5
  # After this many consecutive failed relocalizations a new map is
  # initialized (0: never give up on the lost map). 1: the new map's
  # initialization starts with the first failed frame while every frame is
  # still relocalized in the lost map (and the other maps), and the first to
  # succeed wins. kitti00_200 occluded for 2 s at frame 100: the new map
  # starts on the first clean frame (30: 11 frames later); the 14 runs of
  # tools/recovery_bench.sh and the plain sequences are unchanged.
  reinit_after_frames: 1
  # Until that new map is made, each frame is first relocalized in the lost
  # map, and tracking goes on there when it works.
  relocalize_while_initializing: true
  # Relocalization through place recognition: the frame's BoW vector (the
  # vocabulary built in from data/orb_vocabulary.bin) picks candidate
  # keyframes, and only their map points are matched, so the cost does not
  # grow with the map (docs/place_recognition.md). false: match against every
  # map point.
  place_recognition: true
  # Candidate keyframes tried at most (the best covisibility groups first).
  relocalization_candidates: 8
  # When no candidate works, match against every map point too.
  relocalization_exhaustive_fallback: false
  # The first map is not initialized before this frame of the run (counted
  # from 0); the frames before it are lost as not_initialized. For
  # benchmarks of recovery: a late initialization on undegraded frames, as
  # ORB-SLAM3's at frame 142 of vamr_desk. 0: from the first frame.
  initialize_from_frame: 0
  # A keyframe is due after more than this many frames (ORB-SLAM: the frame
  # rate; 0 takes the sequence's frame rate) ...
  keyframe_max_frames: 0
  # ... or after more than this many while local mapping is idle (ORB-SLAM:
  # 0; in --sequential mode local mapping is always idle) ...
  keyframe_min_frames: 0
  # ... when the frame tracks fewer than this share of the reference
  # keyframe's points (ORB-SLAM monocular: 0.9).
  keyframe_ref_ratio: 0.9
  # ... and, while it still tracks keyframe_weak_ratio of them, only once the
  # camera has moved this share of the median scene depth since the reference
  # keyframe (0: no such test, as ORB-SLAM): a frame that only turned cannot
  # triangulate the scene, only moving objects near it. With
  # mapping.min_baseline_depth_ratio it keeps vamr_desk's map at one scale
  # where a hand moves the board (docs/robustness.md).
  keyframe_min_baseline_depth_ratio: 0.02
  keyframe_weak_ratio: 0.5
  # A frame with fewer keypoints than this share of its reference
  # keyframe's (blur, darkness, noise, an occluder) becomes a keyframe only
  # while the map is young or it tracks fewer than
  # keyframe_degraded_max_inliers points, close to lost (0: no such test, as
  # ORB-SLAM; tracking/keyframe_decision.h has the measurements).
  keyframe_min_keypoint_share: 0.9
  keyframe_degraded_max_inliers: 90
  # A frame tracking fewer inliers than this is a keyframe even while local
  # mapping is busy (0: only when it is idle, as ORB-SLAM's monocular
  # tracker). Threaded runs only: with 50 a moving object on kitti00_200
  # fed as fast as possible took the tracker down in 1-3 of 10 runs, not 4-5.
  keyframe_critical_inliers: 50
  # Final poses of tracked non-keyframes follow their reference keyframe,
  # and culled keyframes the nearest surviving one, through every later
  # bundle adjustment (ORB-SLAM3's trajectory). Off: tracking-time poses
  # (measured: better on vamr_desk so far, see tracking/tracker.h).
  frames_follow_keyframes: false
  # With it off, frames still follow their keyframes' corrections: a loop's pose
  # graph and the global BA after it (not local BA). A synthetic loop:
  # docs/place_recognition.md.
  frames_follow_corrections: true

mapping:
  # Covisible keyframes each new keyframe is triangulated with (ORB-SLAM: 20).
  triangulation_neighbors: 20
  # And up to this many more while there are fewer than that: the keyframes
  # nearest in frame id that are not among them (the last few keyframes when
  # tracking forward; ORB-SLAM3 does so with an IMU), not for keyframes with
  # fewer keypoints than keyframe_min_keypoint_share of the budget. 0:
  # covisible only. Keeps a drive past a moving object in one map.
  triangulation_temporal_neighbors: 3
  # Keyframe pairs whose baseline is under this share of the median scene
  # depth are not triangulated (ORB-SLAM: 0.01, under its own parallax gate;
  # 0.02 = tan 1.15 degrees: with less a pair can only make points nearer
  # than the scene, the wrong ones first where the camera turns past a moving
  # object).
  min_baseline_depth_ratio: 0.02
  # Free keyframes in local bundle adjustment, best covisible first (0: all
  # covisible keyframes, as ORB-SLAM).
  local_ba_max_keyframes: 0
  # Fewest fixed keyframes in local bundle adjustment (the map's first one
  # counts); with fewer, the oldest local ones are fixed too. One fixed
  # camera leaves the scale free, and it drifts: 2 holds vamr_desk's scale
  # (frames 0-389 3.8 -> 1.8 mm; 1: ORB-SLAM's window; docs/robustness.md).
  local_ba_min_fixed_keyframes: 2
  # New points nearer to either keyframe than this share of its median
  # scene depth are dropped (0: none are; ORB-SLAM has no such test): moving
  # objects triangulate near the camera and shrink the map (0.3: vamr_desk's
  # map shrinks 2.4x instead of 24x where a hand moves the board).
  min_point_depth_share: 0
  # Remove redundant keyframes (90% of their points seen by 3 others).
  cull_keyframes: true
  # Loop detection after each keyframe (place recognition among the map's
  # older keyframes, consistent over 3 keyframes, Sim(3) verified): events of
  # type loop.
  detect_loops: true
  # Correct a detected loop: its side of the map moved by the loop's Sim(3),
  # the shared points merged, a Sim(3) pose graph over all keyframes (no
  # global BA yet). On the synthetic loop (docs/place_recognition.md) it
  # takes the keyframe ATE from 1.58 to 0.59 cm.
  correct_loops: true
  # Loops with fewer Sim(3) inliers are reported, not corrected (ORB-SLAM
  # asks 40 matches).
  loop_correction_min_inliers: 40
  # Merge maps (needs detect_loops): a keyframe of the active map recognized
  # in an older map moves the active map into it (Sim(3), scale included),
  # fuses the points both saw and adjusts the welding window; events of type
  # merge, rows in map_merges. On a synthetic room circled after a jump that
  # forced a second map: one map at the end, global ATE 0.52 -> 0.13 m.
  merge_maps: true
  # Merges with fewer Sim(3) inliers are not made.
  merge_min_inliers: 40
  # Check and refine a merge's Sim(3) by projecting the recognized keyframe's
  # covisible window into the recognizing keyframe and its neighbours
  # (ORB-SLAM3's DetectCommonRegionsFromBoW): at least merge_check_min_matches
  # matches in the keyframe, and 30 in each of merge_check_confirming_neighbors
  # of its neighbours, whose baselines fix the scale. The refinement runs
  # merge_check_rounds times (the first on matches at 8 px, the others at 5).
  merge_check: true
  merge_check_min_matches: 80
  merge_check_confirming_neighbors: 3
  merge_check_rounds: 1
  # The same check and refinement for loops, before they are corrected.
  loop_check: false
  # After a merge's welding BA, the rest of the merged map follows the
  # keyframes it moved, by a Sim(3) pose graph (ORB-SLAM3's MergeLocal).
  merge_follow_welding_window: true
  # A bundle adjustment of the whole map after a corrected loop or a merge
  # (10 iterations; threaded runs: in its own thread, which a later loop or
  # merge restarts; --sequential: at once).
  global_ba: true

recovery:
  # A frame is recovered with at least this many inlier 2D-3D matches (as
  # tracking.min_inliers).
  min_inliers: 30
  # Window of the search of the neighbour's points around the predicted pose
  # (pixels at octave 0; doubled when too few match).
  neighbor_radius_px: 15.0
  # The walk back from a (re)initialization or relocalization ends after
  # this many unrecoverable frames in a row.
  max_consecutive_failures: 30
  # Novel recovered frames become keyframes: they see less than
  # keyframe_ref_ratio of their best keyframe's points and lie at least
  # keyframe_min_gap frames from every keyframe (and below). Off: forward
  # tracking is identical to --no-recovery (docs/robustness.md has both).
  insert_keyframes: true
  # A frame that cannot be registered against its neighbour's points is
  # tried again with new points triangulated between the neighbour and a
  # recovered frame up to three frames after it (local mapping's tests);
  # from then on every recovered frame of the walk gets such points. They
  # serve one walk and do not enter the map.
  triangulate_points: true
  keyframe_ref_ratio: 0.9
  keyframe_min_gap: 5
  # Nor does a degraded frame (fewer keypoints than this share of
  # features.num_features: blurred, dark), nor one that moved less than this
  # share of its points' median depth from its best keyframe (as
  # tracking.keyframe_min_baseline_depth_ratio).
  keyframe_min_keypoint_share: 0.8
  keyframe_min_baseline_depth_ratio: 0.02
