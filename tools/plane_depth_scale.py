#!/usr/bin/env python3
"""Scale drift of a run over a planar scene, from depths (optional helper).

For every posed frame of a slamdb database, the depth of each matched map point
in the estimated camera is divided by the true depth of the same keypoint: its
ray, under the ground-truth pose, met with the plane z = 0 of the ground truth's
world. The median ratio per frame is the estimate's scale there; the script
prints its median per window of frames and the largest over the smallest.

Use it where the ground truth is the pose relative to a plane that can move
within itself: vamr_desk's is the camera relative to a checkerboard lying on the
desk, which a hand slides over the desk from about frame 390; the camera's height
and tilt over the desk stay true there, its position along the desk does not,
so slamdb_eval's window scales only hold before frame 390 and these hold for
the whole sequence.

usage: plane_depth_scale.py RUN.db GROUNDTRUTH.txt CAMERA.yaml [--window N]
Needs numpy (Debian: python3-numpy; run it with /usr/bin/python3).
"""
import argparse
import os
import sqlite3
import struct
import sys

import numpy as np

from slamdb_helpers import quat_to_matrix, read_camera, read_tum, run_main


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('db')
    parser.add_argument('groundtruth')
    parser.add_argument('camera')
    parser.add_argument('--window', type=int, default=100)
    args = parser.parse_args()
    fx, fy, cx, cy = read_camera(args.camera)
    gt = read_tum(args.groundtruth)
    if not os.path.isfile(args.db):
        raise FileNotFoundError(2, 'No such file or directory', args.db)
    db = sqlite3.connect('file:' + args.db + '?mode=ro', uri=True)
    points = {r[0]: np.array(r[1:4]) for r in
              db.execute('SELECT point_id, x, y, z FROM map_points')}
    scale = {}
    query = ('SELECT f.frame_id, f.timestamp, f.qw, f.qx, f.qy, f.qz, f.tx, f.ty, f.tz, '
             'm.pairs, ff.keypoints FROM frames f JOIN frame_point_matches m USING (frame_id) '
             'JOIN frame_features ff USING (frame_id) WHERE f.qw IS NOT NULL')
    for fid, ts, qw, qx, qy, qz, tx, ty, tz, pairs, kp_blob in db.execute(query):
        truth = gt.get(round(ts, 4))
        if truth is None:
            continue
        world_from_cam_r, center = truth
        cam_from_world_r = quat_to_matrix(qx, qy, qz, qw)
        t = np.array([tx, ty, tz])
        keypoints = np.frombuffer(kp_blob, dtype='<f4').reshape(-1, 6)
        ratios = []
        for i in range(0, len(pairs), 12):
            kp, pid = struct.unpack('<iq', pairs[i:i + 12])
            if pid not in points:
                continue
            est_depth = (cam_from_world_r @ points[pid] + t)[2]
            ray = world_from_cam_r @ np.array([(keypoints[kp, 0] - cx) / fx,
                                               (keypoints[kp, 1] - cy) / fy, 1.0])
            if abs(ray[2]) < 1e-9:
                continue
            true_depth = -center[2] / ray[2]
            if true_depth > 0:
                ratios.append(est_depth / true_depth)
        if ratios:
            scale[fid] = float(np.median(ratios))
    if not scale:
        sys.exit('plane_depth_scale: no frame of %s has a pose, matches and ground truth' % args.db)
    windows = []
    last = max(scale)
    for first in range(0, last + 1, args.window):
        values = [s for f, s in scale.items() if first <= f < first + args.window]
        if values:
            windows.append(float(np.median(values)))
            print('frames %4d-%4d  depth scale %.3f  (%d frames)' %
                  (first, first + args.window - 1, windows[-1], len(values)))
    print('window depth scale max/min %.2f' % (max(windows) / min(windows)))


if __name__ == '__main__':
    run_main(main, 'plane_depth_scale')
