"""Shared by the optional Python helpers in tools/ (numpy only)."""
import numpy as np


def quat_to_matrix(x, y, z, w):
    """Rotation matrix of a unit quaternion (TUM order: qx qy qz qw)."""
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def read_camera_values(path):
    """The numeric `key: value` entries of a flat camera.yaml."""
    values = {}
    for line in open(path):
        line = line.split('#')[0]
        if ':' in line:
            key, value = line.split(':', 1)
            try:
                values[key.strip()] = float(value)
            except ValueError:
                pass
    return values


def read_camera(path):
    """fx, fy, cx, cy of a flat `key: value` camera.yaml."""
    values = read_camera_values(path)
    return values['fx'], values['fy'], values['cx'], values['cy']


def read_tum(path):
    """{timestamp rounded to 0.1 ms: (world_from_cam rotation, camera centre)}."""
    poses = {}
    for line in open(path):
        if line.startswith('#') or not line.strip():
            continue
        v = [float(x) for x in line.split()]
        poses[round(v[0], 4)] = (quat_to_matrix(*v[4:8]), np.array(v[1:4]))
    return poses


def run_main(main, program):
    """Runs main(); a user's error (missing or unreadable file, bad database,
    camera file without fx/fy/cx/cy) ends in one line and exit code 1."""
    import sqlite3
    import sys
    try:
        main()
    except OSError as e:
        sys.exit('%s: %s: %s' % (program, e.filename, e.strerror))
    except sqlite3.Error as e:
        sys.exit('%s: database: %s' % (program, e))
    except KeyError as e:
        sys.exit('%s: camera file has no %s' % (program, e))
    except ValueError as e:
        sys.exit('%s: %s' % (program, e))
