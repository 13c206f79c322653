#!/usr/bin/env python3
"""Does the ground truth agree with the images? (optional helper)

For frame pairs (f, f + GAP) of a slamdb run, the ORB features the database
stores are matched by brute force (mutual nearest neighbours, ratio 0.7, at
most 50 bits), independently of slamdb's tracking. Each match's Sampson
distance (pixels) to the epipolar geometry of the pair is computed twice:
under the ground truth's relative motion and under the run's estimate. Where
the ground truth is the camera's motion through a static scene, both medians
are about a pixel; where the ground truth follows something else (vamr_desk:
the checkerboard, which a hand slides over the desk from about frame 390),
the ground truth's median grows to many pixels while the estimate's stays.
Rotation and translation direction are checked; scale is not (it cancels).

usage: gt_epipolar_check.py RUN.db GROUNDTRUTH.txt CAMERA.yaml
         [--first F] [--last L] [--step S] [--gap G]
Needs numpy (Debian: python3-numpy; run it with /usr/bin/python3).
"""
import argparse
import os
import sqlite3
import sys

import numpy as np

from slamdb_helpers import quat_to_matrix, read_camera, read_tum, run_main


def rigid(rotation, translation):
    """4x4 matrix [R t; 0 1]."""
    t = np.eye(4)
    t[:3, :3] = rotation
    t[:3, 3] = translation
    return t


def sampson_px(b_from_a, xa, xb, fx):
    r, t = b_from_a[:3, :3], b_from_a[:3, 3]
    tx = np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]])
    e = tx @ r
    ea = xa @ e.T
    eb = xb @ e
    num = np.sum(xb * ea, axis=1) ** 2
    den = ea[:, 0] ** 2 + ea[:, 1] ** 2 + eb[:, 0] ** 2 + eb[:, 1] ** 2
    return np.sqrt(num / np.maximum(den, 1e-30)) * fx


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('db')
    parser.add_argument('groundtruth')
    parser.add_argument('camera')
    parser.add_argument('--first', type=int, default=0)
    parser.add_argument('--last', type=int, default=10 ** 9)
    parser.add_argument('--step', type=int, default=30)
    parser.add_argument('--gap', type=int, default=5)
    args = parser.parse_args()
    fx, fy, cx, cy = read_camera(args.camera)
    gt = {}
    for ts, (rotation, center) in read_tum(args.groundtruth).items():
        gt[ts] = np.linalg.inv(rigid(rotation, center))  # cam_from_world
    if not os.path.isfile(args.db):
        raise FileNotFoundError(2, 'No such file or directory', args.db)
    db = sqlite3.connect('file:' + args.db + '?mode=ro', uri=True)
    frames = {}
    for fid, ts, qw, qx, qy, qz, tx, ty, tz in db.execute(
            'SELECT frame_id, timestamp, qw, qx, qy, qz, tx, ty, tz FROM frames '
            'WHERE qw IS NOT NULL'):
        truth = gt.get(round(ts, 4))
        if truth is not None:
            frames[fid] = (truth, rigid(quat_to_matrix(qx, qy, qz, qw), [tx, ty, tz]))

    def features(fid):
        kp, desc = db.execute('SELECT keypoints, descriptors FROM frame_features '
                              'WHERE frame_id = ?', (fid,)).fetchone()
        k = np.frombuffer(kp, dtype='<f4').reshape(-1, 6)
        d = np.unpackbits(np.frombuffer(desc, dtype=np.uint8).reshape(-1, 32), axis=1)
        return k, d

    print('%6s %6s %7s %9s %12s %12s' % ('frame', 'other', 'matches', 'flow_px',
                                         'gt_med_px', 'est_med_px'))
    rows = 0
    for a in range(args.first, args.last + 1, args.step):
        b = a + args.gap
        if a not in frames or b not in frames:
            continue
        ka, da = features(a)
        kb, dbb = features(b)
        dist = (da[:, None, :] != dbb[None, :, :]).sum(axis=2)
        nearest = dist.argmin(axis=1)
        two = np.sort(dist, axis=1)[:, :2]
        ok = (two[:, 0] < 0.7 * two[:, 1]) & (two[:, 0] < 50)
        ok &= dist.argmin(axis=0)[nearest] == np.arange(len(nearest))
        i = np.where(ok)[0]
        j = nearest[i]
        if len(i) < 8:
            continue
        xa = np.c_[(ka[i, 0] - cx) / fx, (ka[i, 1] - cy) / fy, np.ones(len(i))]
        xb = np.c_[(kb[j, 0] - cx) / fx, (kb[j, 1] - cy) / fy, np.ones(len(i))]
        gt_err = sampson_px(frames[b][0] @ np.linalg.inv(frames[a][0]), xa, xb, fx)
        est_err = sampson_px(frames[b][1] @ np.linalg.inv(frames[a][1]), xa, xb, fx)
        flow = np.hypot(kb[j, 0] - ka[i, 0], kb[j, 1] - ka[i, 1])
        print('%6d %6d %7d %9.1f %12.2f %12.2f' % (a, b, len(i), np.median(flow),
                                                 np.median(gt_err), np.median(est_err)))
        rows += 1
    if rows == 0:
        sys.exit('gt_epipolar_check: no frame pair of %s has poses, ground truth and features'
                 % args.db)


if __name__ == '__main__':
    run_main(main, 'gt_epipolar_check')
