# Per-walk distance error by the walk's length, from `inav eval --json` over ms-indoor walks: is
# a method's per-walk distance error a scale (the same share on every walk) or a length-free
# error of about a metre (what the walk's ends, the taps at the waypoints or the truth put on
# it)? Prints, for each method with a distance figure, the mean |ratio − 1| and the signed
# error in metres by length bin, a fit of the absolute error's square to a² + (b·L)², and for
# two methods (--pair A,B) the correlation of their per-walk log ratios and their geometric blends.
#
#   inav eval ../shared/data/ms-indoor/site1/F[1-4]/*.txt.gz --stride pendulum \
#     --model models/folds/both-warp-seed1/both-b3-velocity-speed.json \
#     --only dl-velocity,pdr-pendulum,pdr,fused-dl --json > out/dist.json
#   python research/scripts/distance_by_length.py out/dist.json --pair dl-velocity,pdr-pendulum
#
# Needs numpy. docs/learned.md, "The per-walk distance error by the walk's length".
import gzip, json, math, sys
import numpy as np

BINS = ((0, 15), (15, 25), (25, 40), (40, 80), (80, math.inf))
args = [a for a in sys.argv[1:] if not a.startswith('--')]
pair = next((sys.argv[i + 1].split(',') for i, a in enumerate(sys.argv) if a == '--pair'), None)


def polyline_m(f):
    """The waypoint polyline's length, m (the truth's distance)."""
    w = []
    for line in gzip.open(f, 'rt'):
        p = line.rstrip('\n').split('\t')
        if len(p) >= 4 and p[1] == 'TYPE_WAYPOINT':
            w.append((float(p[2]), float(p[3])))
    return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(w, w[1:]))


d = json.load(open(args[0]))
trials = [t for t in d['trials'] if t['methods']]
names = sorted({k for t in trials for k, m in t['methods'].items() if m['distance']['n']})
# Only walks every method scores, so that the columns compare the same walks.
rows = [t for t in trials if all(k in t['methods'] and t['methods'][k]['distance']['n'] for k in names)]
length = np.array([polyline_m(t['file']) for t in rows])
ratio = {k: np.array([t['methods'][k]['distance']['p50_ratio'] for t in rows]) for k in names}
print(f'{len(rows)} walks scored by every one of {", ".join(names)}; truth length p50 {np.median(length):.1f} m')
for k in names:
    r = ratio[k]
    ae = np.abs(r - 1) * length
    a2, b2 = np.linalg.lstsq(np.vstack([np.ones(len(r)), length ** 2]).T, ae ** 2, rcond=None)[0]
    print(f'\n{k}: mean per-walk error {np.mean(np.abs(r - 1)) * 100:.1f} %, ratio p50 {np.median(r):.3f}; '
          f'|error|² fit: {math.sqrt(max(a2, 0)):.2f} m length-free, {math.sqrt(max(b2, 0)) * 100:.1f} % of the length')
    for lo, hi in BINS:
        s = (length >= lo) & (length < hi)
        if s.any():
            se = (r[s] - 1) * length[s]
            print(f'  {lo:>3}-{hi:<4} m: {s.sum():3d} walks, mean |error| {np.mean(np.abs(r[s] - 1)) * 100:5.1f} %, '
                  f'signed median {np.median(se):+.2f} m (mean {np.mean(se):+.2f} m), ratio p50 {np.median(r[s]):.3f}')
if pair:
    a, b = (np.log(ratio[k]) for k in pair)
    print(f'\n{pair[0]} and {pair[1]}: per-walk log ratios correlate {np.corrcoef(a, b)[0, 1]:.2f}')
    for w in (0.3, 0.5, 0.7):
        c = np.exp(w * a + (1 - w) * b)
        print(f'  geometric blend, {w:.1f} on {pair[0]}: mean per-walk error {np.mean(np.abs(c - 1)) * 100:.1f} %, ratio p50 {np.median(c):.3f}')
