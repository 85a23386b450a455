#!/usr/bin/env python3
"""Reference values for src/wmm.rs: the World Magnetic Model 2025 through pygeomag
(pip install pygeomag==1.1.0), on the same coefficient file (src/wmm/WMM_2025.COF).

Prints latitude, longitude, height (m), decimal year, declination, inclination (degrees) and
intensity (nT) for the points of `wmm::tests::REFERENCE` and of `tests/native/map_real.rs`
(ms-indoor site1 F1's centre).
"""
import os

from pygeomag import GeoMag

COF = os.path.join(os.path.dirname(__file__), "..", "src", "wmm", "WMM_2025.COF")
POINTS = [
    (30.27, 120.12, 0, 2025.0), (30.27, 120.12, 0, 2027.5), (40.0, -105.0, 0, 2025.0),
    (0.0, 0.0, 0, 2025.5), (-45.0, 170.0, 1000, 2029.9), (49.4613, 11.05, 0, 2026.0),
    (60.0, -150.0, 0, 2025.0), (36.6, -4.47, 0, 2026.9),
    (30.293259503201366, 120.07540749999798, 0, 2026.0),
]

g = GeoMag(coefficients_file=COF)
for lat, lon, h, t in POINTS:
    r = g.calculate(glat=lat, glon=lon, alt=h / 1000.0, time=t)
    print(f"{lat} {lon} {h} {t} D {r.d:.4f} I {r.i:.4f} F {r.f:.1f}")
