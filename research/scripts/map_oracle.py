# How far is the map-aided method from its goal when told what it has to estimate? Per ms-indoor
# walk, in hindsight from the waypoints: the heading offset (the rotation about waypoint 1 that
# best fits the `gyro` walk, magnetic start less the declination, to the waypoints) and the
# distance scale (the waypoint polyline's length over the walk's own between the first and the
# last waypoint); then `map-gyro` started with that offset (σ 3°) and step length (0.7 m × the
# scale, σ 0.03), beside the magnetic start. A diagnostic that uses the truth: it tunes nothing.
#
#   python research/scripts/map_oracle.py ../shared/data/ms-indoor/site1/B1 [--smoothed] [--model FILE]
#
# With `--model FILE` (a dl-velocity model), the method is `map-gyro-dl` with that model, and the
# scale is not told (its steps are the pendulum's and the model's, not a fixed step to scale).
#
# Needs numpy and `cargo build --release --bin inav` (INAV overrides target/release/inav).
# docs/map.md, "How far the goal is: what the method would need to be told".
import glob, gzip, json, math, os, subprocess, sys
import numpy as np
INAV = os.environ.get('INAV', 'target/release/inav')
DECL = -5.6  # the World Magnetic Model at the site (data README)
VIEW = '--smoothed' if '--smoothed' in sys.argv else '--live'
MODEL = next((sys.argv[i + 1] for i, a in enumerate(sys.argv) if a == '--model'), None)
METHOD = 'map-gyro-dl' if MODEL else 'map-gyro'
dirs = [d for i, d in enumerate(sys.argv[1:], 1) if not d.startswith('--') and sys.argv[i - 1] != '--model']
files = sorted(f for d in dirs for f in glob.glob(f'{d}/*.txt.gz'))


def waypoints(f):
    t0, out = None, []
    for line in gzip.open(f, 'rt'):
        if line.startswith('#\tstartTime:'):
            t0 = int(line.split(':')[1])
        p = line.rstrip('\n').split('\t')
        if len(p) >= 4 and p[1] == 'TYPE_WAYPOINT':
            out.append(((int(p[0]) - t0) / 1000.0, float(p[2]), float(p[3])))
    return out


def rot(th):
    return np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])


def map_errors(f, decl, extra, ps):
    cmd = [INAV, 'eval', f, '--map', 'auto', '--protocol', 'start-position', '--declination', str(decl), VIEW,
           '--only', METHOD, '--json', '--particle-settings', json.dumps(ps)] + (['--map-model', MODEL] if MODEL else []) + extra
    return json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)['trials'][0]['errors_m'].get(METHOD, [])


offsets, scales, e_pdr, e_pdr_rot, e_map, e_map_off, e_map_both = [], [], [], [], [], [], []
for f in files:
    w = waypoints(f)
    if len(w) < 2:
        continue
    tr = np.array(json.loads(subprocess.run([INAV, 'replay', f, '--method', 'gyro', '--json', '--trajectory'], capture_output=True, text=True, check=True).stdout)['trajectory'])
    at = lambda t: np.array([np.interp(t, tr[:, 0], tr[:, 1]), np.interp(t, tr[:, 0], tr[:, 2])])
    p0 = at(w[0][0])
    P = np.array([at(t) - p0 for t, _, _ in w[1:]]) @ rot(-math.radians(DECL)).T  # true north
    Q = np.array([[x, y] for _, x, y in w[1:]]) - np.array(w[0][1:])
    th = math.atan2(np.sum(P[:, 0] * Q[:, 1] - P[:, 1] * Q[:, 0]), np.sum(P[:, 0] * Q[:, 0] + P[:, 1] * Q[:, 1]))
    inside = tr[(tr[:, 0] >= w[0][0]) & (tr[:, 0] <= w[-1][0])]
    walked = np.sum(np.hypot(*np.diff(np.vstack([at(w[0][0]), inside[:, 1:], at(w[-1][0])]), axis=0).T))
    truth = sum(math.hypot(b[1] - a[1], b[2] - a[2]) for a, b in zip(w, w[1:]))
    sc = min(max(truth / max(walked, 1e-6), 0.6), 1.5)
    offsets.append(math.degrees(th))
    scales.append(sc)
    e_pdr += list(np.hypot(*(P - Q).T))
    e_pdr_rot += list(np.hypot(*(P @ rot(th).T - Q).T))
    e_map += map_errors(f, DECL, [], {'seed': 1})
    e_map_off += map_errors(f, DECL - math.degrees(th), [], {'seed': 1, 'start_heading_sd_deg': 3.0})
    if not MODEL:
        e_map_both += map_errors(f, DECL - math.degrees(th), ['--step-length', str(0.7 * sc)], {'seed': 1, 'start_heading_sd_deg': 3.0, 'start_scale_sd': 0.03})

pc = lambda v: ' / '.join('%.2f' % np.percentile(v, q) for q in (50, 75, 90))
a = np.abs(offsets)
print(f'{len(offsets)} walks, {VIEW[2:]}; p50 / p75 / p90')
print(f'hindsight offset from the magnetic start, |deg|: {pc(a)} (more than 15 deg: {np.mean(a > 15):.0%}); distance scale p10 / p50 / p90 {np.percentile(scales, 10):.2f} / {np.percentile(scales, 50):.2f} / {np.percentile(scales, 90):.2f}')
print(f'gyro, magnetic start (m): {pc(e_pdr)}; turned by the hindsight offset: {pc(e_pdr_rot)}')
both = f'; hindsight offset and distance scale: {pc(e_map_both)}' if e_map_both else ''
print(f'{METHOD}, magnetic start (m): {pc(e_map)}; hindsight offset: {pc(e_map_off)}{both}')
