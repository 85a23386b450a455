//! The World Magnetic Model (WMM2025, NOAA NCEI and the British Geological Survey; public
//! domain): the Earth's main field at a place and time, for the magnetic declination a floor
//! plan's location gives when the caller gives none.
//!
//! Degree and order 12, valid 2025.0-2030.0 (times outside are refused). Geodetic latitude and
//! longitude on WGS-84, height above the ellipsoid; the spherical harmonic sum of the model's
//! report (Chulliat et al., *The US/UK World Magnetic Model for 2025-2030*), with Schmidt
//! semi-normalised Legendre functions. The coefficient file is the model's own `WMM.COF`
//! (`src/wmm/WMM_2025.COF`). Checked against `pygeomag` (`scripts/wmm_reference.py`).

/// The model's epoch, decimal year.
pub const EPOCH: f64 = 2025.0;
/// The last time it is valid for, decimal year.
pub const VALID_UNTIL: f64 = 2030.0;
const DEGREE: usize = 12;
/// Geomagnetic reference radius, m.
const RADIUS_M: f64 = 6_371_200.0;
/// WGS-84 semi-major axis, m, and flattening.
const WGS84_A_M: f64 = 6_378_137.0;
const WGS84_F: f64 = 1.0 / 298.257_223_563;

const COF: &str = include_str!("wmm/WMM_2025.COF");

/// Gauss coefficients `(n, m, g, h, ġ, ḣ)`, nT and nT/year, from the coefficient file.
fn coefficients() -> impl Iterator<Item = (usize, usize, f64, f64, f64, f64)> {
    COF.lines().skip(1).filter_map(|line| {
        let v: Vec<&str> = line.split_whitespace().collect();
        if v.len() != 6 {
            return None;
        }
        let n: usize = v[0].parse().ok()?;
        let m: usize = v[1].parse().ok()?;
        let f = |i: usize| v[i].parse::<f64>().ok();
        ((1..=DEGREE).contains(&n) && m <= n).then_some((n, m, f(2)?, f(3)?, f(4)?, f(5)?))
    })
}

/// The main field's components at a place and time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Field {
    /// North, nT.
    pub north_nt: f64,
    /// East, nT.
    pub east_nt: f64,
    /// Down, nT.
    pub down_nt: f64,
}

impl Field {
    /// Declination, degrees east of true north.
    pub fn declination_deg(&self) -> f64 {
        self.east_nt.atan2(self.north_nt).to_degrees()
    }
    /// Inclination (dip), degrees below the horizontal.
    pub fn inclination_deg(&self) -> f64 {
        self.down_nt.atan2(self.north_nt.hypot(self.east_nt)).to_degrees()
    }
    /// Total intensity, nT.
    pub fn intensity_nt(&self) -> f64 {
        self.north_nt.hypot(self.east_nt).hypot(self.down_nt)
    }
}

/// The field at geodetic latitude and longitude (degrees), height above the ellipsoid (m) and
/// decimal year; `None` for a time outside [`EPOCH`]..=[`VALID_UNTIL`], a value not finite, a
/// latitude beyond ±90° or within 1e-6° of a pole (where the declination has no meaning).
pub fn field(lat_deg: f64, lon_deg: f64, height_m: f64, year: f64) -> Option<Field> {
    if !(lat_deg.is_finite() && lon_deg.is_finite() && height_m.is_finite() && year.is_finite()) {
        return None;
    }
    if !(EPOCH..=VALID_UNTIL).contains(&year) || lat_deg.abs() > 90.0 - 1e-6 || height_m.abs() > 1e6 {
        return None;
    }
    let dt = year - EPOCH;
    let (phi, lambda) = (lat_deg.to_radians(), lon_deg.to_radians());
    // Geodetic to geocentric spherical.
    let e2 = WGS84_F * (2.0 - WGS84_F);
    let rc = WGS84_A_M / (1.0 - e2 * phi.sin().powi(2)).sqrt();
    let p = (rc + height_m) * phi.cos();
    let z = (rc * (1.0 - e2) + height_m) * phi.sin();
    let r = p.hypot(z);
    let phi_c = (z / r).asin();
    // Legendre functions of cos θ, θ the geocentric colatitude: x = sin φ', s = cos φ'.
    let (x, s) = (phi_c.sin(), phi_c.cos());
    let mut pnm = [[0.0f64; DEGREE + 1]; DEGREE + 1]; // [n][m], unnormalised
    for m in 0..=DEGREE {
        // P_m^m = (2m−1)!! s^m; P_{m+1}^m = (2m+1) x P_m^m; then the three-term recursion.
        let mut pmm = 1.0;
        for k in 1..=m {
            pmm *= (2 * k - 1) as f64 * s;
        }
        pnm[m][m] = pmm;
        if m < DEGREE {
            pnm[m + 1][m] = (2 * m + 1) as f64 * x * pmm;
        }
        for n in m + 2..=DEGREE {
            pnm[n][m] = ((2 * n - 1) as f64 * x * pnm[n - 1][m] - (n + m - 1) as f64 * pnm[n - 2][m]) / (n - m) as f64;
        }
    }
    // Schmidt semi-normalisation: sqrt((2 − δ_m0)(n−m)!/(n+m)!).
    let fact = |k: usize| (1..=k).map(|i| i as f64).product::<f64>();
    let schmidt = |n: usize, m: usize| ((if m == 0 { 1.0 } else { 2.0 }) * fact(n - m) / fact(n + m)).sqrt();
    let (mut b_r, mut b_theta, mut b_lambda) = (0.0, 0.0, 0.0);
    for (n, m, g0, h0, gd, hd) in coefficients() {
        let (g, h) = (g0 + dt * gd, h0 + dt * hd);
        let k = schmidt(n, m);
        let pn = k * pnm[n][m];
        // dP/dθ = (n x P_n^m − (n+m) P_{n−1}^m) / sin θ.
        let prev = if n > m { pnm[n - 1][m] } else { 0.0 };
        let dpn = k * (n as f64 * x * pnm[n][m] - (n + m) as f64 * prev) / s;
        let ar = (RADIUS_M / r).powi(n as i32 + 2);
        let (sin_ml, cos_ml) = (m as f64 * lambda).sin_cos();
        let c = g * cos_ml + h * sin_ml;
        b_r += (n + 1) as f64 * ar * c * pn;
        b_theta -= ar * c * dpn;
        b_lambda += ar * m as f64 * (g * sin_ml - h * cos_ml) * pn / s;
    }
    // Geocentric north, east, down; then turned to the geodetic vertical.
    let (xc, yc, zc) = (-b_theta, b_lambda, -b_r);
    let psi = phi_c - phi;
    let north = xc * psi.cos() - zc * psi.sin();
    let down = xc * psi.sin() + zc * psi.cos();
    let f = Field { north_nt: north, east_nt: yc, down_nt: down };
    (f.north_nt.is_finite() && f.east_nt.is_finite() && f.down_nt.is_finite()).then_some(f)
}

/// The declination, degrees east of true north, at a place (degrees, height m) and decimal
/// year ([`field`]).
pub fn declination_deg(lat_deg: f64, lon_deg: f64, height_m: f64, year: f64) -> Option<f64> {
    field(lat_deg, lon_deg, height_m, year).map(|f| f.declination_deg())
}

/// A Unix time (ms) as a decimal year (UTC; leap years counted).
pub fn decimal_year(unix_ms: f64) -> f64 {
    if !unix_ms.is_finite() {
        return f64::NAN;
    }
    let days = (unix_ms / 86_400_000.0).floor() as i64;
    // Civil date of a day count since 1970-01-01 (Howard Hinnant's algorithm), for the year.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    let leap = (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
    let start = days_from_civil(year);
    let len = if leap { 366.0 } else { 365.0 };
    year as f64 + (unix_ms / 86_400_000.0 - start as f64) / len
}

/// Days from 1970-01-01 to 1 January of `year`.
fn days_from_civil(year: i64) -> i64 {
    let y = year - 1; // January counts as month 13 of the year before
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let doy = (153 * 10 + 2) / 5; // 1 January: March-based day of year 306
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `pygeomag` 1.1.0 on the same coefficient file (`scripts/wmm_reference.py`): declination,
    /// inclination (degrees) and intensity (nT).
    const REFERENCE: &[(f64, f64, f64, f64, f64, f64, f64)] = &[
        (30.27, 120.12, 0.0, 2025.0, -6.0224, 46.1889, 48901.6),
        (30.27, 120.12, 0.0, 2027.5, -6.1091, 46.3116, 48984.6),
        (40.0, -105.0, 0.0, 2025.0, 7.667, 66.133, 51354.8),
        (0.0, 0.0, 0.0, 2025.5, -3.9546, -30.1915, 31826.5),
        (-45.0, 170.0, 1000.0, 2029.9, 25.7772, -70.1557, 58297.6),
        (49.4613, 11.05, 0.0, 2026.0, 4.2342, 65.5113, 49124.7),
        (60.0, -150.0, 0.0, 2025.0, 14.3906, 73.0442, 54578.2),
        (36.6, -4.47, 0.0, 2026.9, 0.4632, 50.1029, 43434.8),
    ];

    #[test]
    fn matches_the_reference_implementation() {
        for &(lat, lon, h, t, d, i, f) in REFERENCE {
            let got = field(lat, lon, h, t).unwrap();
            assert!((got.declination_deg() - d).abs() < 0.01, "D at ({lat}, {lon}, {t}): {} against {d}", got.declination_deg());
            assert!((got.inclination_deg() - i).abs() < 0.01, "I at ({lat}, {lon}, {t}): {} against {i}", got.inclination_deg());
            assert!((got.intensity_nt() - f).abs() < 1.0, "F at ({lat}, {lon}, {t}): {} against {f}", got.intensity_nt());
        }
    }

    #[test]
    fn outside_its_validity_or_domain_it_says_so() {
        assert!(field(30.0, 120.0, 0.0, 2024.9, ).is_none() && field(30.0, 120.0, 0.0, 2030.1).is_none());
        assert!(field(f64::NAN, 0.0, 0.0, 2026.0).is_none() && field(90.0, 0.0, 0.0, 2026.0).is_none() && field(91.0, 0.0, 0.0, 2026.0).is_none());
        assert!(declination_deg(0.0, 400.0, 0.0, 2026.0).is_some(), "a longitude wraps");
    }

    #[test]
    fn decimal_years() {
        assert!((decimal_year(0.0) - 1970.0).abs() < 1e-12);
        // 2025-01-01T00:00:00Z and 2026-07-02T12:00:00Z (day 182.5 of 365).
        assert!((decimal_year(1_735_689_600_000.0) - 2025.0).abs() < 1e-9);
        assert!((decimal_year(1_782_993_600_000.0) - (2026.0 + 182.5 / 365.0)).abs() < 1e-9);
        // 2024 is a leap year: 2024-12-31T12:00Z is day 365.5 of 366.
        assert!((decimal_year(1_735_646_400_000.0) - (2024.0 + 365.5 / 366.0)).abs() < 1e-9);
        assert!(decimal_year(f64::NAN).is_nan());
    }
}
