"""Each method's figures of an `inav eval --json` / `inav experiment --json` report, a line each:
landmark p50 / p75 / p90, walking-heading p75, distance ratio (mean |error|), and for methods with
a covariance the share inside 1σ / 2σ and the mean NEES. Used by fused_experiments.sh and
same_step_length.sh.

    python3 research/scripts/summary.py REPORT.json
"""
import json
import sys

d = json.load(open(sys.argv[1]))
for k, v in sorted(d["methods"].items()):
    c = v.get("consistency")
    cs = f" inside 1σ {c['inside_1sigma_pct']:.0f} % 2σ {c['inside_2sigma_pct']:.0f} % mean NEES {c['mean_nees']:.1f}" if c else ""
    h = v["heading_error_deg"]["p75"]
    dist = v["distance"]
    print(f"  {k:26s} n {v['n']:4d} p50 {v['p50_m']:.2f} p75 {v['p75_m']:.2f} p90 {v['p90_m']:.2f} heading p75 {h:.1f}° "
          f"distance {dist['p50_ratio']:.3f} ({dist['mean_abs_error_pct']:.1f} %){cs}")
