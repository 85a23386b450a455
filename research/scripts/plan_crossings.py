# Which plan polygons do the straight segments between consecutive waypoints cross, by name?
#
#   python research/scripts/plan_crossings.py ../shared/data/ms-indoor/site1/B1 [WALK_PREFIX]
#
# An ms-indoor floor folder (geojson_map.json, floor_info.json, the walks): every polygon but the
# outline (feature 0) in the floor's metre frame (docs/map.md: x east of the outline's smallest
# longitude, y north of its smallest latitude, Web Mercator scaled by the cosine of the middle
# latitude; its extent is printed beside floor_info.json's), then per polygon name the segments
# between consecutive waypoints (1 m or longer) that run more than 0.3 m inside it. With
# WALK_PREFIX, each segment of those walks with the polygons it crosses. Needs shapely (PyPI).
import json, math, gzip, glob, sys, collections
from shapely.geometry import shape, LineString, Point
from shapely.ops import transform
import warnings
warnings.filterwarnings('ignore', category=DeprecationWarning)
R = 6378137.0
floor_dir = sys.argv[1]
g = json.load(open(f'{floor_dir}/geojson_map.json'))
outline = shape(g['features'][0]['geometry'])
lon0, lat0, lon1, lat1 = outline.bounds
latm = (lat0 + lat1) / 2
c = math.cos(math.radians(latm))
def merc_y(lat): return R * math.log(math.tan(math.pi / 4 + math.radians(lat) / 2))
def tfv(xs, ys, z=None):
    import numpy as np
    xs = np.asarray(xs); ys = np.asarray(ys)
    return (R * np.radians(xs - lon0) * c, (R * np.log(np.tan(np.pi / 4 + np.radians(ys) / 2)) - merc_y(lat0)) * c)
out_m = transform(tfv, outline)
print('extent', out_m.bounds, json.load(open(f'{floor_dir}/floor_info.json'))['map_info'])
rooms = []
for f in g['features'][1:]:
    try:
        rooms.append((f['properties'].get('name') or '?', transform(tfv, shape(f['geometry'])).buffer(0)))
    except Exception as e:
        pass
stat = collections.defaultdict(lambda: [0, 0.0, 0])  # name: segments crossing, metres inside, polygons
for n, _ in rooms: stat[n][2] += 1
nseg = 0
for fn in sorted(glob.glob(f'{floor_dir}/*.txt.gz')):
    wps = []
    for line in gzip.open(fn, 'rt', errors='replace'):
        p = line.rstrip('\n').split('\t')
        if len(p) >= 4 and p[1] == 'TYPE_WAYPOINT':
            wps.append((float(p[2]), float(p[3])))
    for a, b in zip(wps, wps[1:]):
        seg = LineString([a, b])
        if seg.length < 1.0: continue
        nseg += 1
        for n, poly in rooms:
            if seg.intersects(poly):
                inside = seg.intersection(poly).length
                if inside > 0.3:
                    stat[n][0] += 1; stat[n][1] += inside
print('segments', nseg)
for n, (k, m, np_) in sorted(stat.items(), key=lambda kv: -kv[1][1])[:25]:
    print(f'{n:24s} polygons {np_:4d} segments crossing {k:4d} metres inside {m:7.1f}')
if len(sys.argv) > 2:
    for fn in sorted(glob.glob(f'{floor_dir}/{sys.argv[2]}*.txt.gz')):
        wps = [tuple(map(float, l.split('\t')[2:4])) for l in gzip.open(fn, 'rt') if '\tTYPE_WAYPOINT\t' in l]
        for a, b in zip(wps, wps[1:]):
            seg = LineString([a, b])
            hits = [(n, round(seg.intersection(p).length, 1)) for n, p in rooms if seg.intersects(p)]
            print(fn[-30:], a, b, hits)
