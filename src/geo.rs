//! Local east/north coordinates around a reference point (WGS-84, tangent-plane approximation).
//!
//! Within a building (< 1 km) the error of this approximation is far below a millimetre per
//! metre. Uses the ellipsoid's meridian and prime-vertical radii of curvature at the reference.

use crate::sample::{Landmark, LandmarkPosition};

/// WGS-84 semi-major axis, m.
pub const WGS84_A_M: f64 = 6_378_137.0;
/// WGS-84 first eccentricity squared.
pub const WGS84_E2: f64 = 6.694_379_990_14e-3;

/// A reference point and its local scale factors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalTangent {
    lat0_deg: f64,
    lon0_deg: f64,
    m_per_deg_lat: f64,
    m_per_deg_lon: f64,
}

impl LocalTangent {
    /// Tangent plane at `(lat0_deg, lon0_deg)`.
    pub fn new(lat0_deg: f64, lon0_deg: f64) -> Self {
        let phi = lat0_deg.to_radians();
        let s2 = phi.sin().powi(2);
        let w = (1.0 - WGS84_E2 * s2).sqrt();
        let r_meridian = WGS84_A_M * (1.0 - WGS84_E2) / (w * w * w);
        let r_normal = WGS84_A_M / w;
        let k = std::f64::consts::PI / 180.0;
        Self { lat0_deg, lon0_deg, m_per_deg_lat: r_meridian * k, m_per_deg_lon: r_normal * phi.cos() * k }
    }
    /// `(east, north)` in metres of a point.
    pub fn to_en(&self, lat_deg: f64, lon_deg: f64) -> (f64, f64) {
        ((lon_deg - self.lon0_deg) * self.m_per_deg_lon, (lat_deg - self.lat0_deg) * self.m_per_deg_lat)
    }
    /// `(lat, lon)` in degrees of a local point.
    pub fn to_geodetic(&self, east_m: f64, north_m: f64) -> (f64, f64) {
        (self.lat0_deg + north_m / self.m_per_deg_lat, self.lon0_deg + east_m / self.m_per_deg_lon)
    }
}

/// Landmarks in two position frames (WGS-84 and a floor plan) cannot share one local frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("landmarks mix WGS-84 and floor-plan positions")]
pub struct MixedFrames;

/// East/north metres of every landmark around the first one: WGS-84 landmarks through the local
/// tangent plane at the first; floor-plan landmarks as plan x, y (east, north up to the plan's
/// unknown rotation) minus the first's. Empty for no landmarks.
pub fn landmarks_en(landmarks: &[Landmark]) -> Result<Vec<(f64, f64)>, MixedFrames> {
    let Some(first) = landmarks.first() else { return Ok(Vec::new()) };
    match first.position {
        LandmarkPosition::Wgs84 { lat_deg, lon_deg } => {
            let tangent = LocalTangent::new(lat_deg, lon_deg);
            landmarks
                .iter()
                .map(|l| match l.position {
                    LandmarkPosition::Wgs84 { lat_deg, lon_deg } => Ok(tangent.to_en(lat_deg, lon_deg)),
                    LandmarkPosition::PlanM { .. } => Err(MixedFrames),
                })
                .collect()
        }
        LandmarkPosition::PlanM { x_m: x0, y_m: y0 } => landmarks
            .iter()
            .map(|l| match l.position {
                LandmarkPosition::PlanM { x_m, y_m } => Ok((x_m - x0, y_m - y0)),
                LandmarkPosition::Wgs84 { .. } => Err(MixedFrames),
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn round_trip_and_scale() {
        let t = LocalTangent::new(49.4613, 11.1110);
        let (e, n) = t.to_en(49.4613 + 0.001, 11.1110 + 0.001);
        // One millidegree of latitude is about 111.2 m; of longitude at 49.46° about 72.5 m.
        assert!((n - 111.2).abs() < 0.2, "{n}");
        assert!((e - 72.5).abs() < 0.2, "{e}");
        let (lat, lon) = t.to_geodetic(e, n);
        assert!((lat - 49.4623).abs() < 1e-12 && (lon - 11.1120).abs() < 1e-12);
    }
}
