#!/usr/bin/env python3
"""Offline check of the foot-gcp gyroscope's saturation (docs/foot.md, issue 11).

The LORD 3DM-GX5 on the foot clips its rate at about 8.85 rad/s (its ±500 °/s range) in fast
swings: the samples sit on a plateau. This writes a copy of every foot-gcp walk with each clipped
run replaced by a cubic Hermite curve through the samples on either side of it, with the slopes
there, and its footprint file beside it, so that `inav eval` can score the copy against the same
truth:

    python3 research/scripts/foot_gyro_saturation.py [DATA_DIR] [OUT_DIR] [THRESHOLD_RPS]
    target/release/inav eval OUT_DIR/walk{32,34,36,39,40}.csv.gz     # held-out walks

Defaults: ../shared/data, out/foot-gcp-desaturated, 8.6 rad/s. Standard library only.
"""
import gzip
import os
import shutil
import sys

DATA = sys.argv[1] if len(sys.argv) > 1 else "../shared/data"
OUT = sys.argv[2] if len(sys.argv) > 2 else "out/foot-gcp-desaturated"
THRESHOLD = float(sys.argv[3]) if len(sys.argv) > 3 else 8.6
GYRO_COLUMNS = (4, 5, 6)  # Time, accel x y z (g), gyro x y z (rad/s), ...


def hermite(t, g, a, b):
    """Values over the clipped run a+1..b-1 from the samples a and b and the slopes beside them."""
    s0 = (g[a] - g[a - 1]) / (t[a] - t[a - 1])
    s1 = (g[b + 1] - g[b]) / (t[b + 1] - t[b])
    span = t[b] - t[a]
    for k in range(a + 1, b):
        u = (t[k] - t[a]) / span
        yield k, ((2 * u**3 - 3 * u**2 + 1) * g[a] + (u**3 - 2 * u**2 + u) * span * s0
                  + (-2 * u**3 + 3 * u**2) * g[b] + (u**3 - u**2) * span * s1)


def desaturate(rows):
    t = [float(r[0]) for r in rows]
    fixed = 0
    for col in GYRO_COLUMNS:
        g = [float(r[col]) for r in rows]
        i = 0
        while i < len(g):
            if abs(g[i]) <= THRESHOLD:
                i += 1
                continue
            j = i
            while j < len(g) and abs(g[j]) > THRESHOLD and (g[j] > 0) == (g[i] > 0):
                j += 1
            if i >= 2 and j < len(g) - 1:
                for k, v in hermite(t, g, i - 1, j):
                    if abs(v) > abs(g[k]):  # only ever raise a clipped sample
                        rows[k][col] = f"{v:.6f}"
                        fixed += 1
            i = j
    return fixed


def main():
    src = os.path.join(DATA, "foot-gcp")
    os.makedirs(OUT, exist_ok=True)
    for name in sorted(f for f in os.listdir(src) if f.endswith(".csv.gz")):
        lines = gzip.open(os.path.join(src, name), "rt").read().splitlines()
        head = [l for l in lines if not l[:1].isdigit()]
        rows = [l.split(",") for l in lines if l[:1].isdigit()]
        fixed = desaturate(rows)
        with gzip.open(os.path.join(OUT, name), "wt") as f:
            f.write("\n".join(head + [",".join(r) for r in rows]) + "\n")
        truth = name.replace(".csv.gz", "_gcp.csv")
        shutil.copy(os.path.join(src, truth), os.path.join(OUT, truth))
        print(f"{name}: {fixed} gyroscope values above {THRESHOLD} rad/s reconstructed")


if __name__ == "__main__":
    main()
