#!/usr/bin/env python3
"""Can the offset between where the phone points and where its holder walks be measured from
the accelerometer? (docs/fused.md, commit 8c9a284). Numpy only.

For every IPIN log given: the acceleration is rotated into east-north-up with the phone's own
orientation (`AHRS` records), and on each landmark segment (3 m or longer, its ends trimmed by 15 %
of its duration) the walking axis is the principal axis of the horizontal acceleration (2 s
windows, axes averaged modulo 180°). Compared with the true bearing (landmark to landmark) and
with the direction the phone's y axis points: per segment, |phone − truth|, |PCA − truth| (modulo
180°) and |PCA − phone|; then the phone's heading corrected by each walk's median PCA offset.

    D=../shared/data/ipin2023
    python3 scripts/walking_offset_pca.py $D/IPIN2023_T3_TrainingTrial{01,02,21,22,23}_*.txt.gz
"""
import gzip, math, sys
import numpy as np


def wrap(a, half=180.0):
    return (a + half) % (2 * half) - half


def read(path):
    acc, quat, posi = [], [], []
    for line in gzip.open(path, 'rt'):
        p = line.strip().split(';')
        if p[0] == 'ACCE':
            acc.append([float(p[1]), float(p[3]), float(p[4]), float(p[5])])
        elif p[0] == 'AHRS':
            quat.append([float(p[1]), float(p[6]), float(p[7]), float(p[8])])
        elif p[0] == 'POSI':
            posi.append([float(p[1]), float(p[3]), float(p[4])])
    return np.array(acc), np.array(quat), np.array(posi)


def segments(path):
    acc, quat, posi = read(path)
    lat0, lon0 = posi[0, 1], posi[0, 2]
    east = (posi[:, 2] - lon0) * math.cos(math.radians(lat0)) * 111320.0
    north = (posi[:, 1] - lat0) * 110540.0
    i = np.clip(np.searchsorted(quat[:, 0], acc[:, 0]), 0, len(quat) - 1)
    x, y, z = quat[i, 1], quat[i, 2], quat[i, 3]
    w = np.sqrt(np.clip(1 - x * x - y * y - z * z, 0, 1))
    rot = np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], 1)
    a_enu = np.einsum('nij,nj->ni', rot, acc[:, 1:])
    out = []
    for k in range(len(posi) - 1):
        t0, t1 = posi[k, 0], posi[k + 1, 0]
        m = (acc[:, 0] > t0 + 0.15 * (t1 - t0)) & (acc[:, 0] < t1 - 0.15 * (t1 - t0))
        if m.sum() < 100 or math.hypot(east[k + 1] - east[k], north[k + 1] - north[k]) < 3:
            continue
        truth = math.degrees(math.atan2(north[k + 1] - north[k], east[k + 1] - east[k]))
        dev_y = rot[m][:, :, 1]
        phone = math.degrees(math.atan2(dev_y[:, 1].mean(), dev_y[:, 0].mean()))
        h = a_enu[m, :2] - a_enu[m, :2].mean(0)
        doubled = []
        for s in range(0, len(h) - 99, 50):
            v = np.linalg.eigh(np.cov(h[s:s + 100].T))[1][:, 1]
            doubled.append(2 * math.atan2(v[1], v[0]))
        axis = math.degrees(math.atan2(np.mean(np.sin(doubled)), np.mean(np.cos(doubled)))) / 2
        out.append((wrap(phone - truth), wrap(axis - truth, 90), wrap(axis - phone, 90)))
    return np.array(out)


per_walk = [segments(p) for p in sys.argv[1:]]
s = np.concatenate(per_walk)
q = lambda v: np.percentile(np.abs(v), [50, 75]).round(1)
print(f"{len(s)} segments of {len(per_walk)} walks, |error| p50 / p75, degrees:")
print(f"  phone's heading against the truth   {q(s[:, 0])}")
print(f"  walking axis (PCA) against it       {q(s[:, 1])}")
print(f"  walking axis against the phone      {q(s[:, 2])}")
corrected = np.concatenate([wrap(w[:, 0] + np.median(w[:, 2])) for w in per_walk])
print(f"  phone + the walk's median offset    {q(corrected)}")
print("  each walk's median offset:", np.round([np.median(w[:, 2]) for w in per_walk], 1))
