#!/usr/bin/env python3
"""vamr_desk's moving checkerboard: a desk-only copy, and matches per body (optional helper).

vamr_desk's ground truth is the camera relative to its checkerboard (9 x 6
inner corners, 4 cm squares, the world's z = 0 plane); from about frame 390 a
hand slides and turns the board over the desk. The board's outline (corners
plus the white border, BOARD below) projected through the ground truth and the
camera's radial distortion marks the board in every frame.

  vamr_board.py mask SEQ OUT --first N
      copies the sequence SEQ (rgb.txt, camera.yaml, groundtruth.txt, images/)
      to OUT with the board painted grey from frame N on (earlier images are
      symbolic links): a run on OUT sees only the static desk there, so its
      trajectory is the desk-relative one the ground truth cannot give.
  vamr_board.py split RUN.db SEQ [--first A] [--last B] [--step S]
      per frame: the run's matched map points on the board and on the desk
      (and how many were made before frame 380, before the board moved), with
      each group's median depth scale (estimated depth over the true depth to
      the plane, as plane_depth_scale.py): two bodies tracked at once show as
      two scales.

Needs numpy (Debian: python3-numpy; run it with /usr/bin/python3) and, for
mask, ImageMagick's convert.
"""
import argparse
import os
import shutil
import sqlite3
import struct
import subprocess
import sys

import numpy as np

from slamdb_helpers import (quat_to_matrix, read_camera, read_camera_values, read_tum,
                            run_main)

# The board in its own frame (metres): the 10 x 7 squares and the paper's border.
BOARD = (-0.07, 0.39, -0.07, 0.27)


def read_distortion(path):
    values = read_camera_values(path)
    return values.get('k1', 0.0), values.get('k2', 0.0)


def outline(samples=25):
    x0, x1, y0, y1 = BOARD
    t = np.linspace(0, 1, samples)
    sides = [np.stack([x0 + (x1 - x0) * t, np.full_like(t, y0)], 1),
             np.stack([np.full_like(t, x1), y0 + (y1 - y0) * t], 1),
             np.stack([x1 - (x1 - x0) * t, np.full_like(t, y1)], 1),
             np.stack([np.full_like(t, x0), y1 - (y1 - y0) * t], 1)]
    xy = np.concatenate(sides)
    return np.concatenate([xy, np.zeros((len(xy), 1))], 1)


def project(pose, points, camera, distortion):
    """Distorted pixels of world points under a (world_from_cam, centre) pose."""
    world_from_cam, centre = pose
    fx, fy, cx, cy = camera
    k1, k2 = distortion
    xc = (world_from_cam.T @ (points - centre).T).T
    x, y = xc[:, 0] / xc[:, 2], xc[:, 1] / xc[:, 2]
    r2 = x * x + y * y
    d = 1 + k1 * r2 + k2 * r2 * r2
    return np.stack([fx * x * d + cx, fy * y * d + cy], 1)


def frame_list(seq):
    frames = []
    for line in open(os.path.join(seq, 'rgb.txt')):
        if line.startswith('#') or not line.strip():
            continue
        ts, path = line.split()[:2]
        frames.append((float(ts), path))
    return frames


def mask(args):
    camera = read_camera(os.path.join(args.seq, 'camera.yaml'))
    distortion = read_distortion(os.path.join(args.seq, 'camera.yaml'))
    gt = read_tum(os.path.join(args.seq, 'groundtruth.txt'))
    if os.path.exists(args.out):
        raise ValueError(args.out + ': exists')
    tmp = args.out + '.partial'
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(os.path.join(tmp, 'images'))
    for name in ('rgb.txt', 'camera.yaml', 'groundtruth.txt'):
        shutil.copy(os.path.join(args.seq, name), tmp)
    edge = outline()
    for index, (ts, path) in enumerate(frame_list(args.seq)):
        source = os.path.abspath(os.path.join(args.seq, path))
        target = os.path.join(tmp, path)
        if index < args.first or round(ts, 4) not in gt:
            os.symlink(source, target)
            continue
        uv = project(gt[round(ts, 4)], edge, camera, distortion)
        polygon = 'polygon ' + ' '.join('%.1f,%.1f' % (u, v) for u, v in uv)
        subprocess.run(['convert', source, '-fill', 'gray50', '-draw', polygon, target],
                       check=True)
    os.rename(tmp, args.out)


def split(args):
    fx, fy, cx, cy = read_camera(os.path.join(args.seq, 'camera.yaml'))
    gt = read_tum(os.path.join(args.seq, 'groundtruth.txt'))
    if not os.path.isfile(args.db):
        raise FileNotFoundError(2, 'No such file or directory', args.db)
    db = sqlite3.connect('file:' + args.db + '?mode=ro', uri=True)
    points = {r[0]: (np.array(r[1:4]), r[4]) for r in
              db.execute('SELECT point_id, x, y, z, created_frame_id FROM map_points')}
    x0, x1, y0, y1 = BOARD
    query = ('SELECT f.timestamp, f.qw, f.qx, f.qy, f.qz, f.tx, f.ty, f.tz, m.pairs, '
             'ff.keypoints FROM frames f JOIN frame_point_matches m USING (frame_id) '
             'JOIN frame_features ff USING (frame_id) WHERE f.frame_id = ? AND f.qw IS NOT NULL')
    for fid in range(args.first, args.last + 1, args.step):
        row = db.execute(query, (fid,)).fetchone()
        if row is None or round(row[0], 4) not in gt:
            continue
        world_from_cam, centre = gt[round(row[0], 4)]
        cam_from_world = quat_to_matrix(row[2], row[3], row[4], row[1])
        t = np.array(row[5:8])
        keypoints = np.frombuffer(row[9], dtype='<f4').reshape(-1, 6)
        groups = {'board': [], 'desk': []}
        old = {'board': 0, 'desk': 0}
        for i in range(0, len(row[8]), 12):
            kp, pid = struct.unpack('<iq', row[8][i:i + 12])
            if pid not in points:
                continue
            position, created = points[pid]
            ray = world_from_cam @ np.array([(keypoints[kp, 0] - cx) / fx,
                                             (keypoints[kp, 1] - cy) / fy, 1.0])
            if abs(ray[2]) < 1e-9 or -centre[2] / ray[2] <= 0:
                continue
            hit = centre - centre[2] / ray[2] * ray
            body = 'board' if x0 <= hit[0] <= x1 and y0 <= hit[1] <= y1 else 'desk'
            true_depth = (world_from_cam.T @ (hit - centre))[2]
            groups[body].append((cam_from_world @ position + t)[2] / true_depth)
            old[body] += created < 380
        print('frame %4d  ' % fid + '  '.join(
            '%s %3d (made before 380: %3d) scale %s' %
            (body, len(v), old[body], '%.2f' % np.median(v) if v else 'n/a')
            for body, v in groups.items()))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    sub = parser.add_subparsers(dest='command', required=True)
    m = sub.add_parser('mask')
    m.add_argument('seq')
    m.add_argument('out')
    m.add_argument('--first', type=int, default=380)
    s = sub.add_parser('split')
    s.add_argument('db')
    s.add_argument('seq')
    s.add_argument('--first', type=int, default=370)
    s.add_argument('--last', type=int, default=735)
    s.add_argument('--step', type=int, default=10)
    args = parser.parse_args()
    mask(args) if args.command == 'mask' else split(args)


if __name__ == '__main__':
    run_main(main, 'vamr_board')
