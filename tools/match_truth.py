#!/usr/bin/python3
"""Where do feature correspondences deviate from the truth, on a simulated dataset?

For the first frames of a `flexstereo sim` dataset (with depth0/), detects FAST/ORB corners on the
CLAHE-equalised left image as the vision stage does, projects each into the right camera with the
rendered depth and the true T_c1_c2, refines the right position with Lucas-Kanade from there, and
reports the correspondence error (refined - true projection) for corners on smooth surfaces and for
corners whose window spans a depth discontinuity (an occlusion edge: the match there is a T-junction of
two surfaces, not one 3-D point). Errors across the epipolar lines (vertical for a horizontal baseline)
are what biases a relative pose; a mean that differs by image quadrant shows up as a rotation.

Usage: /usr/bin/python3 tools/match_truth.py DATASET [--frames N] [--window 11] [--edge-ratio 1.2]
Needs numpy, OpenCV and PyYAML for /usr/bin/python3 (Debian: python3-numpy python3-opencv python3-yaml).
"""
import argparse
import os
import sys

import cv2
import numpy as np
import yaml


def quat_to_matrix(w, x, y, z):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def read_poses(path):
    rows = [l.split(',') for l in open(path) if l.strip() and not l.startswith('#')]
    return np.array([int(r[0]) for r in rows]), [np.array(list(map(float, r[1:8]))) for r in rows]


def camera(sensor, name):
    c = sensor[name]
    if c.get('distortion_model', 'none') != 'none':
        sys.exit(f'{name}: distorted cameras are not handled here (simulated pinhole datasets only)')
    fx, fy, cx, cy = c['intrinsics']
    return np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1.0]])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('dataset')
    ap.add_argument('--frames', type=int, default=10, help='frames to use from the start (default 10)')
    ap.add_argument('--window', type=int, default=11, help='LK window [px], as vision.yaml subpixel_window_px')
    ap.add_argument('--edge-ratio', type=float, default=1.2,
                    help='a corner is on an occlusion edge when max/min depth in its window exceeds this')
    a = ap.parse_args()
    d = a.dataset
    if not os.path.isdir(os.path.join(d, 'mav0', 'depth0')):
        sys.exit(f'{d}: no mav0/depth0 (render with camera.write_depth: true)')
    sensor = yaml.safe_load(open(os.path.join(d, 'sensor.yaml')))
    K1, K2 = camera(sensor, 'cam0'), camera(sensor, 'cam1')
    stamps, poses = read_poses(os.path.join(d, 'mav0', 'groundtruth', 'T_c1_c2.csv'))
    orb = cv2.ORB_create(1000, 1.2, 1, fastThreshold=20)
    clahe = cv2.createCLAHE(2.0, (4, 4))
    h = a.window // 2
    err, edge, quad = [], [], []
    names = sorted(os.listdir(os.path.join(d, 'mav0', 'cam0', 'data')), key=lambda n: int(n.split('.')[0]))
    for name in names[:a.frames]:
        t = int(name.split('.')[0])
        L = clahe.apply(cv2.imread(os.path.join(d, 'mav0', 'cam0', 'data', name), cv2.IMREAD_GRAYSCALE))
        R = clahe.apply(cv2.imread(os.path.join(d, 'mav0', 'cam1', 'data', name), cv2.IMREAD_GRAYSCALE))
        Z = cv2.imread(os.path.join(d, 'mav0', 'depth0', 'data', name.replace('.png', '.tiff')), cv2.IMREAD_UNCHANGED)
        pose = poses[int(np.argmin(np.abs(stamps - t)))]
        p, Rm = pose[:3], quat_to_matrix(*pose[3:])
        pts = np.array([k.pt for k in orb.detect(L, None)], np.float32)
        u, v = pts[:, 0], pts[:, 1]
        z = cv2.remap(Z, u.reshape(-1, 1), v.reshape(-1, 1), cv2.INTER_NEAREST).ravel()
        x1 = np.linalg.solve(K1, np.stack([u, v, np.ones_like(u)])) * z  # x_c1 = R x_c2 + p
        x2 = Rm.T @ (x1 - p.reshape(3, 1))
        proj = (K2 @ (x2 / x2[2]))[:2].T.astype(np.float32)
        tracked, ok, _ = cv2.calcOpticalFlowPyrLK(L, R, pts, proj.copy(), winSize=(a.window, a.window), maxLevel=0,
                                                  flags=cv2.OPTFLOW_USE_INITIAL_FLOW)
        e = tracked - proj
        for i in range(len(pts)):
            if not ok[i, 0] or not np.isfinite(z[i]) or np.hypot(*e[i]) > 2.0:
                continue
            r0, c0 = int(v[i]), int(u[i])
            w = Z[max(0, r0 - h):r0 + h + 1, max(0, c0 - h):c0 + h + 1]
            w = w[np.isfinite(w)]
            err.append(e[i])
            edge.append(w.size > 0 and w.max() / max(w.min(), 1e-9) > a.edge_ratio)
            quad.append((int(u[i] >= K1[0, 2]), int(v[i] >= K1[1, 2])))
    err, edge = np.array(err), np.array(edge)
    print(f'{d}: {len(err)} corners over {min(a.frames, len(names))} frames; error = LK match - true projection [px]')
    print('| corners | count | mean x | mean y | median abs y | mean y by quadrant (left-top, right-top, left-bottom, right-bottom) |')
    print('|---|---|---|---|---|---|')
    for label, m in (('smooth', ~edge), ('occlusion edge', edge)):
        by_q = []
        for q in ((0, 0), (1, 0), (0, 1), (1, 1)):
            mq = m & np.array([qq == q for qq in quad])
            by_q.append(f'{err[mq, 1].mean():+.3f} ({mq.sum()})' if mq.sum() else '-')
        if m.sum():
            print(f'| {label} | {m.sum()} | {err[m, 0].mean():+.3f} | {err[m, 1].mean():+.3f} | '
                  f'{np.median(np.abs(err[m, 1])):.3f} | {", ".join(by_q)} |')


if __name__ == '__main__':
    main()
