-- Queries for a slamdb database (schema/slamdb.sql), for the sqlite3 shell:
--
--   sqlite3 -header -column run.db < schema/examples.sql
--
-- or one at a time (copy the statement). Each query below starts with a
-- "-- name:" line; tests/sql_examples_test.cc runs every one of them on a
-- real run and checks its figures against slamdb's own reading of the file.

-- name: loss_stretches
-- Every stretch of frames the tracker lost (consecutive frame ids), why,
-- how much of it the recovery worker brought back, and the event that
-- ended it (the next init, reinit or relocalization; empty when the run
-- ended first).
WITH untracked AS (
  SELECT frame_id, status, lost_reason,
         frame_id - row_number() OVER (ORDER BY frame_id) AS stretch
  FROM frames WHERE lost_reason IS NOT NULL
), stretches AS (
  SELECT min(frame_id) AS first_frame, max(frame_id) AS last_frame,
         count(*) AS frames, sum(status = 'recovered') AS recovered,
         group_concat(DISTINCT lost_reason) AS lost_reasons
  FROM untracked GROUP BY stretch
)
SELECT s.first_frame, s.last_frame, s.frames, s.recovered, s.lost_reasons,
       (SELECT e.type || ' at frame ' || e.frame_id FROM events e
        WHERE e.frame_id > s.last_frame
          AND e.type IN ('init', 'reinit', 'relocalization')
        ORDER BY e.frame_id, e.event_id LIMIT 1) AS ended_by
FROM stretches s ORDER BY s.first_frame;

-- name: lost_frames_by_reason
-- Untracked frames by the tracker's reason, and what recovery made of them.
SELECT lost_reason, count(*) AS frames,
       sum(status = 'recovered') AS recovered,
       sum(status = 'unrecoverable') AS unrecoverable,
       sum(status = 'lost') AS still_lost
FROM frames WHERE lost_reason IS NOT NULL
GROUP BY lost_reason ORDER BY frames DESC, lost_reason;

-- name: recovered_frames
-- Frames the recovery worker brought back: why they had been lost, the time
-- it took, how many map points they matched and how far the final pose is
-- from the rough (predicted) one, in map units.
SELECT frame_id, lost_reason, round(recover_ms, 3) AS recover_ms, is_keyframe,
       num_matched_points, round(rough_translation_change, 4) AS rough_change
FROM recovered_frames ORDER BY frame_id;

-- name: recovery_points
-- Map points created from keyframes the recovery worker added, and how many
-- later keyframes observed them (observations hold keyframes' matches; a
-- tracked non-keyframe's matches are in the frame_point_matches blob).
SELECT p.point_id, p.map_id, p.created_frame_id, p.culled,
       count(o.frame_id) AS keyframes_observing,
       coalesce(sum(o.frame_id > p.created_frame_id), 0) AS later_keyframes_observing
FROM map_points p LEFT JOIN observations o ON o.point_id = p.point_id
WHERE p.origin = 'recovery'
GROUP BY p.point_id ORDER BY later_keyframes_observing DESC, p.point_id;

-- name: map_completeness
-- Per map: frames it holds by status and its share of the input frames
-- (frames lost before any map have map_id NULL).
SELECT map_id, count(*) AS frames,
       sum(status = 'tracked') AS tracked, sum(status = 'recovered') AS recovered,
       sum(status IN ('lost', 'unrecoverable')) AS untracked,
       round(1.0 * count(*) / (SELECT count(*) FROM frames), 4) AS share
FROM frames GROUP BY map_id ORDER BY map_id;

-- name: recovery_runs
-- Each run of the recovery worker: the trigger frame, and the summary it
-- wrote when it finished.
SELECT s.frame_id AS trigger_frame, s.detail AS started, e.detail AS finished
FROM events s LEFT JOIN events e
  ON e.type = 'recovery_end' AND e.frame_id = s.frame_id AND e.event_id > s.event_id
WHERE s.type = 'recovery_start' ORDER BY s.event_id;

-- name: map_merges
-- Each merge of the last run: the map that moved (and the frame that made
-- it), the map it moved into, the keyframes that recognized each other, the
-- scale between the two maps and the Sim(3) inliers.
SELECT g.from_map_id, m.created_frame_id AS from_created_at, g.into_map_id,
       g.frame_id, g.into_keyframe_id, round(g.scale, 4) AS scale, g.num_inliers
FROM map_merges g JOIN maps m ON m.map_id = g.from_map_id
WHERE g.run_id = (SELECT max(run_id) FROM runs) ORDER BY g.merge_id;

-- name: maps_at_end
-- The maps the last run ends with (merged ones are gone: their frames are
-- in the map they moved into), with the run's frames in each and each map's
-- share of the run's posed frames.
SELECT map_id, created_frame_id, reason, frames, posed_frames, keyframes,
       round(1.0 * posed_frames / max(1, (SELECT count(*) FROM frames
         WHERE qw IS NOT NULL AND run_id = (SELECT max(run_id) FROM runs))), 4) AS posed_share
FROM maps_at_end ORDER BY map_id;
