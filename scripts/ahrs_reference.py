#!/usr/bin/env python3
"""Reference quaternions from an independent Madgwick implementation (the `ahrs` package).

Reads an x-io CSV (Time (s), Gyroscope X/Y/Z (deg/s), Accelerometer X/Y/Z (g)), runs
`ahrs.filters.Madgwick(...).updateIMU` (and, for one run with a constant magnetometer
reading, `updateMARG`) sample by sample, and writes the quaternions (Madgwick's
own north-west-up earth frame, order w x y z) of every N-th row to a gzip CSV fixture that
`tests/native/ahrs_agreement.rs` compares against `inertial_nav::attitude::Madgwick`.

The fixture holds only row indices and filter outputs, no sensor values or time stamps: the
Rust test reads the recording itself from ../shared/data.

Update k (k >= 1) uses gyro k, accel k and dt = t[k] - t[k-1], exactly what the Rust pipeline
does (accelerometer before gyroscope at equal time stamps). Rows with dt = 0 leave ahrs's state
unchanged up to renormalisation (q + qDot*0); the Rust filter rejects them.

Usage (from the crate root, needs `pip install ahrs`):

    python3 scripts/ahrs_reference.py ../shared/data/xio-gait/short_walk.csv \
        tests/fixtures/ahrs_madgwick_short_walk.csv.gz --every 10
"""
import argparse
import csv
import gzip
import hashlib
import os

import numpy as np
import ahrs
from ahrs.common.orientation import acc2q
from ahrs.filters import Madgwick

# Standard gravity, m/s^2 per g: the same conversion as the Rust x-io reader.
STANDARD_GRAVITY_MPS2 = 9.80665
# Constant magnetometer reading (device frame, uT) of the MARG run; tests/native/ahrs_agreement.rs uses the same.
MARG_FIELD_UT = np.array([20.0, -10.0, -40.0])


def read_xio(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = [h.strip().lower() for h in rows[0]]

    def col(*words):
        for i, h in enumerate(header):
            if all(w in h for w in words):
                return i
        raise SystemExit(f"{path}: no column with {words}")

    it = col("time")
    ig = [col("gyroscope", " " + a) for a in "xyz"]
    ia = [col("accelerometer", " " + a) for a in "xyz"]
    data = np.array([[float(v) for v in r] for r in rows[1:] if r], dtype=float)
    t = data[:, it]
    gyr_rps = data[:, ig] * (np.pi / 180.0)
    acc_mps2 = data[:, ia] * STANDARD_GRAVITY_MPS2
    return t, gyr_rps, acc_mps2


def run(t, gyr, acc, beta, q0, mag=None):
    f = Madgwick(gain=beta)
    q = np.empty((len(t), 4))
    q[0] = q0
    for k in range(1, len(t)):
        dt = t[k] - t[k - 1]
        if mag is None:
            q[k] = f.updateIMU(q[k - 1], gyr=gyr[k], acc=acc[k], dt=dt)
        else:
            q[k] = f.updateMARG(q[k - 1], gyr=gyr[k], acc=acc[k], mag=mag, dt=dt)
    return q


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv", help="x-io CSV, e.g. ../shared/data/xio-gait/short_walk.csv")
    ap.add_argument("out", help="fixture to write (.csv.gz)")
    ap.add_argument("--every", type=int, default=10, help="keep every N-th row (and the last one)")
    args = ap.parse_args()

    t, gyr, acc = read_xio(args.csv)
    with open(args.csv, "rb") as f:
        sha = hashlib.sha256(f.read()).hexdigest()
    dt = np.diff(t)
    zero_gyro = int(np.sum(np.all(gyr == 0.0, axis=1)))
    identity = np.array([1.0, 0.0, 0.0, 0.0])
    runs = [
        ("identity_b0.1", 0.1, "identity", identity, None),
        ("acc2q_b0.1", 0.1, "ahrs acc2q(first accel sample)", acc2q(acc[0].copy()), None),
        ("identity_b0.033", 0.033, "identity", identity, None),
        # The recording has no magnetometer: a constant device-frame field (as from a sensor
        # dominated by hard iron) exercises the MARG equations, not a physical heading.
        ("marg_constmag_b0.1", 0.1, "identity", identity, MARG_FIELD_UT),
    ]
    keep = sorted(set(range(0, len(t), args.every)) | {len(t) - 1})

    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    # No name, mtime=0: the same inputs give a byte-identical fixture.
    with open(args.out, "wb") as raw, gzip.GzipFile(filename="", fileobj=raw, mode="wb", mtime=0) as gz:
        w = lambda s: gz.write(s.encode())
        w("# Madgwick reference quaternions (IMU, and MARG for one run) from an independent implementation.\n")
        w(f"# ahrs {ahrs.__version__}, numpy {np.__version__}: ahrs.filters.Madgwick(gain=beta).updateIMU(q, gyr, acc, dt) / updateMARG(q, gyr, acc, mag, dt)\n")
        w(f"# input: {os.path.basename(args.csv)} (sha256 {sha}), {len(t)} rows; gyro deg/s -> rad/s, accel g -> m/s^2\n")
        w(f"# input facts: {int(np.sum(dt == 0))} rows with dt = 0, {int(np.sum(dt < 0))} with dt < 0, "
          f"max dt {dt.max():.6f} s, {zero_gyro} all-zero gyro rows\n")
        w("# update k >= 1 uses gyro k, accel k, dt = t[k] - t[k-1]; row k = 0 is the initial quaternion\n")
        w("# frame: Madgwick's earth frame north-west-up (device -> NWU), order w,x,y,z\n")
        w(f"# rows: every {args.every}th and the last; produced by scripts/ahrs_reference.py\n")
        for name, beta, init, q0, mag in runs:
            kind = "updateIMU" if mag is None else f"updateMARG with constant mag {' '.join(repr(float(v)) for v in mag)} uT"
            w(f"# run {name}: {kind}, beta {beta} rad/s, init {init}, q0 {' '.join(repr(float(v)) for v in q0)}\n")
        w("run,beta,k,qw,qx,qy,qz\n")
        for name, beta, _, q0, mag in runs:
            q = run(t, gyr, acc, beta, q0, mag)
            for k in keep:
                w(f"{name},{beta},{k}," + ",".join(f"{v:.17g}" for v in q[k]) + "\n")
            print(f"{name}: final q {q[-1]}")
    print(f"wrote {args.out} ({os.path.getsize(args.out)} bytes)")


if __name__ == "__main__":
    main()
