# A probe for the smoothed walk of `map-gyro-dl` (issue 31; docs/map.md, "A second pass from the
# walk's own field offset"): per walk, from the sensors only, the circular mean over its steps of
# the MARG attitude's step heading (`inav replay --method pdr`) less the gyroscope's (`--method
# gyro`, its yaw set once from the magnetometer at the start): the field's offset over the whole
# walk against the one sample the start uses. Then `map-gyro-dl` run again with its start heading
# turned by that offset (through the declination, as research/scripts/map_oracle.py tells its
# offset) and σ SD, its smoothed walk scored beside the magnetic start's. Offline only: the offset
# needs the whole walk.
#
#   python research/scripts/map_second_pass.py B1[,F1,...] MODEL.json SD[,SD...] [SEEDS]
#
# Needs numpy and `cargo build --release --bin inav` (INAV overrides target/release/inav).
import glob, json, math, os, subprocess, sys, numpy as np, concurrent.futures as cf
INAV = os.environ.get('INAV', 'target/release/inav'); DECL = -5.6  # the World Magnetic Model at the site
floors = sys.argv[1].split(','); model = sys.argv[2]; sds = [float(x) for x in sys.argv[3].split(',')]; seeds = int(sys.argv[4]) if len(sys.argv) > 4 else 1
files = sorted(f for fl in floors for f in glob.glob(f'../shared/data/ms-indoor/site1/{fl}/*.txt.gz'))
def headings(f, method):
    out = subprocess.run([INAV, 'replay', f, '--method', method, '--json', '--trajectory'], capture_output=True, text=True).stdout
    tr = np.array(json.loads(out)['trajectory'])
    d = np.diff(tr[:, 1:], axis=0)
    return tr[1:, 0], np.arctan2(d[:, 1], d[:, 0]), np.hypot(d[:, 0], d[:, 1])
def offset(f):
    try:
        t1, h1, l1 = headings(f, 'pdr'); t2, h2, l2 = headings(f, 'gyro')
    except Exception:
        return f, None
    n = min(len(h1), len(h2))
    if n < 3: return f, None
    dd = h1[:n] - h2[:n]
    return f, math.degrees(math.atan2(np.mean(np.sin(dd)), np.mean(np.cos(dd))))
def errs(a):
    f, decl, ps, view = a
    cmd = [INAV, 'eval', f, '--map', 'auto', '--protocol', 'start-position', '--declination', str(decl), view, '--only', 'map-gyro-dl', '--json', '--particle-settings', json.dumps(ps), '--map-model', model]
    r = subprocess.run(cmd, capture_output=True, text=True).stdout
    try: return a, json.loads(r)['trials'][0]['errors_m'].get('map-gyro-dl', []) or []
    except Exception: return a, []
with cf.ThreadPoolExecutor(2) as ex:
    offs = dict(ex.map(offset, files))
ok = [f for f in files if offs.get(f) is not None]
print(len(ok), 'walks; |field offset| p50/p75 %.1f %.1f' % tuple(np.percentile(np.abs([offs[f] for f in ok]), [50, 75])))
jobs = []
for s in range(1, seeds + 1):
    jobs += [(f, DECL, {'seed': s}, '--smoothed') for f in ok]
    for sd in sds:
        # the map's start heading is the magnetic one less the declination: turning it by +o means declination − o
        jobs += [(f, DECL - offs[f], {'seed': s, 'start_heading_sd_deg': sd}, '--smoothed') for f in ok]
res = {}
with cf.ThreadPoolExecutor(2) as ex:
    for (f, decl, ps, view), e in ex.map(errs, jobs):
        key = 'base' if decl == DECL and 'start_heading_sd_deg' not in ps else f"sd{ps['start_heading_sd_deg']}"
        res.setdefault((key, ps['seed']), []).extend(e)
for key in ['base'] + [f'sd{sd}' for sd in sds]:
    v = [np.percentile(res[(key, s)], 75) for s in range(1, seeds + 1)]
    print(key, 'smoothed p75 per seed', [round(x, 3) for x in v], 'mean %.3f' % np.mean(v))
