#!/usr/bin/env python3
"""What the mall's truth itself puts on a walk's distance (issue 32).

The truth of an ms-indoor walk is its waypoint polyline: a position at each waypoint's time.
Model each segment i (waypoint i to i+1, polyline length L_i) as walked by the method over
l_i = s*L_i*(1 + e_i) + eta_{i+1} - eta_i: s the walk's scale (the method's and the walker's),
e_i the speed's change inside the walk (independent from segment to segment, sd_e), eta_i the
along-track error at waypoint i (its time at walking speed, its position along the walk,
sd_eta). The ratio r_i = l_i / L_i of two adjacent segments differs by
  r_{i+1} - r_i = s*(e_{i+1} - e_i) + (eta_{i+2} - eta_{i+1}) / L_{i+1} - (eta_{i+1} - eta_i) / L_i
in which the walk's scale cancels, with variance 2*s²*sd_e² + sd_eta² * A_i,
  A_i = 1/L_i² + (1/L_i + 1/L_{i+1})² + 1/L_{i+1}².
A least-squares line of (r_{i+1} - r_i)² on A_i over every pair of every walk gives sd_eta² as
its slope and 2*sd_e² as its intercept. The method's own along-track error at a waypoint (a
smoothed velocity, a step's quantum) enters sd_eta as the truth's does, so sd_eta bounds the
truth's from above; two methods give two bounds and the smaller is kept.

A walk's distance is read between its first and last waypoint, so the truth puts
eta_last - eta_first on it: a mean absolute per-walk error of about 2*sd_eta/sqrt(pi)/L_walk.

Usage: truth_distance.py INAV MODEL.json FLOOR_DIR... (prints a table; nothing written)
"""
import gzip
import json
import math
import subprocess
import sys
from pathlib import Path


def waypoints(path):
    first = None
    out = []
    with gzip.open(path, "rt", errors="replace") as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            parts = line.rstrip("\n").split("\t")
            try:
                ts = int(parts[0])
            except ValueError:
                continue
            if first is None:
                first = ts
            if len(parts) >= 4 and parts[1] == "TYPE_WAYPOINT":
                out.append(((ts - first) / 1000.0, float(parts[2]), float(parts[3])))
    return out


def position_at(traj, t):
    if t <= traj[0][0]:
        return traj[0][1], traj[0][2]
    for (t0, x0, y0), (t1, x1, y1) in zip(traj, traj[1:]):
        if t0 <= t <= t1:
            u = (t - t0) / (t1 - t0) if t1 > t0 else 1.0
            return x0 + u * (x1 - x0), y0 + u * (y1 - y0)
    return traj[-1][1], traj[-1][2]


def length_between(traj, ta, tb):
    pts = [position_at(traj, ta)] + [(x, y) for t, x, y in traj if ta < t < tb] + [position_at(traj, tb)]
    return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(pts, pts[1:]))


def main():
    inav, model, floors = sys.argv[1], sys.argv[2], sys.argv[3:]
    walks = sorted(p for d in floors for p in Path(d).glob("*.txt.gz"))
    for method in ["dl-velocity", "pdr"]:
        xs, ys, walk_lengths, walk_errors = [], [], [], []
        for w in walks:
            wp = waypoints(w)
            if len(wp) < 2:
                continue
            args = [inav, "replay", str(w), "--method", method, "--json", "--trajectory"]
            if method == "dl-velocity":
                args += ["--model", model]
            r = subprocess.run(args, capture_output=True, text=True)
            if r.returncode != 0:
                continue
            traj = json.loads(r.stdout)["trajectory"]
            if len(traj) < 2:
                continue
            true_l = [math.hypot(b[1] - a[1], b[2] - a[2]) for a, b in zip(wp, wp[1:])]
            est_l = [length_between(traj, a[0], b[0]) for a, b in zip(wp, wp[1:])]
            total_true, total_est = sum(true_l), sum(est_l)
            if total_true < 1.0:
                continue
            walk_lengths.append(total_true)
            walk_errors.append(abs(total_est / total_true - 1.0))
            for (l0, e0), (l1, e1) in zip(zip(true_l, est_l), zip(true_l[1:], est_l[1:])):
                if l0 >= 2.0 and l1 >= 2.0:
                    xs.append(1 / l0**2 + (1 / l0 + 1 / l1) ** 2 + 1 / l1**2)
                    ys.append((e1 / l1 - e0 / l0) ** 2)
        n = len(walk_lengths)
        mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
        slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
        intercept = my - slope * mx
        sd_eta = math.sqrt(max(slope, 0.0))
        sd_e = math.sqrt(max(intercept, 0.0) / 2)
        truth_err = sum(2 * sd_eta / math.sqrt(math.pi) / L for L in walk_lengths) / n
        print(f"| {method} | {n} | {len(xs)} | {sum(walk_errors) / n * 100:.1f} % | {sd_eta:.2f} | {sd_e * 100:.1f} % | {truth_err * 100:.1f} % |")


if __name__ == "__main__":
    print("| method | walks | segment pairs | mean per-walk distance error | sd_eta m | sd_e (speed inside a walk) | what sd_eta puts on a walk, mean |")
    print("|---|---|---|---|---|---|---|")
    main()
