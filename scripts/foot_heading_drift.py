#!/usr/bin/env python3
"""How the foot tracker's heading error grows over a walk (docs/foot.md, commit 8c9a284).

For each `foot_dump` CSV (stance positions beside the surveyed footprints), the heading offset
of every stride (estimated minus surveyed stride direction, a 5-stride running median) is fitted
by least squares against time alone, and against time and the truth's cumulative turn (a
gyroscope scale error grows with turning, a bias with time). Prints the rate in °/min, the scale
in %, and the residual's standard deviation in °. Numpy only.

    for w in 31 33 35 38 32 34 36 39 40; do NO_HDE=1 target/release/examples/foot_dump \\
        ../shared/data/foot-gcp/walk$w.csv.gz > /tmp/n$w.csv; done
    python3 scripts/foot_heading_drift.py /tmp/n{31,33,35,38,32,34,36,39,40}.csv
"""
import csv, math, sys
import numpy as np


def load(path):
    rows = list(csv.DictReader(open(path)))
    return [(float(r['t_start_s']), float(r['est_x_m']), float(r['est_y_m']), float(r['truth_x_m']), float(r['truth_y_m'])) for r in rows]


for path in sys.argv[1:]:
    a = [p for p in load(path) if not math.isnan(p[3])]
    off, turn, ts, cum, prev = [], [], [], 0.0, None
    for i in range(1, len(a)):
        th = math.atan2(a[i][4] - a[i - 1][4], a[i][3] - a[i - 1][3])
        he = math.atan2(a[i][2] - a[i - 1][2], a[i][1] - a[i - 1][1])
        if prev is not None:
            cum += (th - prev + math.pi) % (2 * math.pi) - math.pi
        prev = th
        off.append((he - th + math.pi) % (2 * math.pi) - math.pi)
        turn.append(math.degrees(cum))
        ts.append(a[i][0])
    off = np.degrees(np.unwrap(off))
    om = np.array([np.median(off[max(0, i - 2):i + 3]) for i in range(len(off))])
    t = np.array(ts) - ts[0]
    both = np.c_[np.ones(len(om)), np.array(turn), t]
    c, *_ = np.linalg.lstsq(both, om, rcond=None)
    only = np.c_[np.ones(len(om)), t]
    c2, *_ = np.linalg.lstsq(only, om, rcond=None)
    print(f"{path.split('/')[-1]}: {t[-1]:.0f} s, turned {np.sum(np.abs(np.diff(turn))):.0f}° in all; "
          f"time only {c2[1] * 60:+.1f} °/min (residual {np.std(om - only @ c2):.2f}°); "
          f"time and turn {c[2] * 60:+.1f} °/min, scale {c[1] * 100:+.2f} % (residual {np.std(om - both @ c):.2f}°)")
