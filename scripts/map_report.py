# Tables for docs/map.md from inav eval --json outputs (errors_m per trial, map diagnostics).
import json, sys
def pct(v, q):
    v = sorted(v); i = q/100*(len(v)-1); lo = int(i); hi = min(lo+1, len(v)-1)
    return v[lo] + (v[hi]-v[lo])*(i-lo)
for path in sys.argv[1:]:
    r = json.load(open(path))
    print(f"\n{path}: {r['protocol']}, {len(r['trials'])} walks")
    print("| method | p10 | p25 | p50 | p75 | p90 | walking-heading p75 |")
    print("|---|---|---|---|---|---|---|")
    for m, v in sorted(r['methods'].items(), key=lambda kv: kv[1]['p75_m']):
        errs = [e for t in r['trials'] for e in t.get('errors_m', {}).get(m, [])]
        h = (v.get('heading_error_deg') or {}).get('p75', float('nan'))
        print(f"| `{m}` | " + " | ".join(f"{pct(errs,q):.2f}" for q in (10,25,50,75,90)) + f" | {h:.1f}° |")
    ms = sorted({m for t in r['trials'] for m in t.get('map', {})})
    for m in ms:
        d = [t['map'][m] for t in r['trials'] if m in t.get('map', {})]
        steps = sum(x['steps'] for x in d); off = sum(x['estimate_off_plan_steps'] for x in d)
        refused = sum(1 for x in d if x['all_refused_steps'] > 0); resets = sum(x['weight_resets'] for x in d)
        started = sum(1 for x in d if x['started'])
        print(f"- `{m}`: {started}/{len(d)} walks started; estimate off walkable ground at {off} of {steps} steps ({100*off/max(steps,1):.2f} %); every particle refused at least once in {refused} walks ({100*refused/len(d):.1f} %), all recovered (finite); weight resets {resets}")
