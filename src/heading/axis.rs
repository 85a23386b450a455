//! A building's axis: the azimuth of its walls, modulo 90°, from many directions.
//!
//! Corridors meet at right angles in most buildings, so one number, the axis, gives every
//! corridor's direction. The magnetometer's absolute heading indoors is off by each route's field
//! (5-15° on the IPIN routes, `docs/fused.md`) while the building's axis is the same for all its
//! routes: given to the fused filter ([`crate::nav::fused::BuildingAxisSettings::azimuth_deg`]), it takes
//! that offset out. It comes from a floor plan ([`landmarks_axis`]: surveyed points' segments),
//! or from earlier walks in the building ([`axis_of`] over each walk's learnt dominant direction,
//! [`crate::nav::fused::FusedDiagnostics::dominant_azimuth_deg`]), which averages the routes' fields
//! without any truth.
use serde::Serialize;

use crate::geo::landmarks_en;
use crate::sample::{Landmark, LandmarkPosition};

/// The 4θ circular mean of directions: a building's axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AxisEstimate {
    /// The axis, degrees clockwise from north, in [0, 90).
    pub azimuth_deg: f64,
    /// Mean resultant length of the four-fold directions (1: all on the axis or at right angles
    /// to it; 0: no axis).
    pub concentration: f64,
    /// Circular spread of one direction about the axis, degrees (`√(−2 ln R)/4`).
    pub spread_deg: f64,
    /// Directions averaged (with a positive weight).
    pub n: usize,
}

/// The axis of `(azimuth_deg, weight)` pairs (non-finite or non-positive weights and
/// non-finite azimuths are left out); `None` when none is left or they cancel.
pub fn axis_of(directions: &[(f64, f64)]) -> Option<AxisEstimate> {
    let valid = |&(az, wt): &(f64, f64)| az.is_finite() && wt.is_finite() && wt > 0.0;
    // Weights relative to the largest, so that no sum overflows.
    let wmax = directions.iter().filter(|d| valid(d)).map(|d| d.1).fold(0.0, f64::max);
    let (mut c, mut s, mut w, mut n) = (0.0, 0.0, 0.0, 0);
    for &(az, wt) in directions.iter().filter(|d| valid(d)) {
        let wt = wt / wmax;
        let a = 4.0 * az.rem_euclid(360.0).to_radians();
        c += wt * a.cos();
        s += wt * a.sin();
        w += wt;
        n += 1;
    }
    if n == 0 {
        return None;
    }
    let r = (c.hypot(s) / w).min(1.0);
    if r < 1e-9 {
        return None;
    }
    let az = (s.atan2(c) / 4.0).to_degrees().rem_euclid(90.0);
    // rem_euclid of a tiny negative angle rounds to 90 itself.
    let az = if az >= 90.0 { 0.0 } else { az };
    Some(AxisEstimate { azimuth_deg: az, concentration: r, spread_deg: (-2.0 * r.ln()).max(0.0).sqrt().to_degrees() / 4.0, n })
}

/// Landmarks carry no north: floor-plan positions (their plan's rotation is unknown).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("floor-plan landmarks have no north: the axis needs WGS-84 landmarks")]
pub struct NoNorth;

/// The axis of the segments between consecutive landmarks (WGS-84, so the azimuth is from true
/// north), each weighted by its length; `Ok(None)` with fewer than two distinct landmarks.
pub fn landmarks_axis(landmarks: &[Landmark]) -> Result<Option<AxisEstimate>, NoNorth> {
    if landmarks.iter().any(|l| !matches!(l.position, LandmarkPosition::Wgs84 { .. })) {
        return Err(NoNorth);
    }
    let en = landmarks_en(landmarks).map_err(|_| NoNorth)?;
    Ok(axis_of(&segments(&en)))
}

/// `(azimuth_deg, length_m)` of the segments between consecutive east/north points.
pub fn segments(en: &[(f64, f64)]) -> Vec<(f64, f64)> {
    en.windows(2).map(|w| ((w[1].0 - w[0].0).atan2(w[1].1 - w[0].1).to_degrees(), (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn right_angles_and_opposites_are_one_axis() {
        let a = axis_of(&[(20.0, 1.0), (110.0, 1.0), (200.0, 2.0), (-70.0, 1.0)]).unwrap();
        assert!((a.azimuth_deg - 20.0).abs() < 1e-9 && (a.concentration - 1.0).abs() < 1e-12 && a.n == 4, "{a:?}");
        // Across the 0°/90° seam: 88° and 2° average to 0°, not 45°.
        let b = axis_of(&[(88.0, 1.0), (2.0, 1.0)]).unwrap();
        assert!(b.azimuth_deg.min(90.0 - b.azimuth_deg) < 1e-9, "{b:?}");
        // A diagonal against an axis cancels: no axis.
        assert!(axis_of(&[(0.0, 1.0), (45.0, 1.0)]).is_none());
        assert!(axis_of(&[]).is_none());
        assert!(axis_of(&[(f64::NAN, 1.0), (10.0, f64::INFINITY), (10.0, -1.0)]).is_none());
    }

    #[test]
    fn segments_are_azimuths() {
        // North, then east: 0° and 90°.
        let s = segments(&[(0.0, 0.0), (0.0, 10.0), (5.0, 10.0)]);
        assert!((s[0].0 - 0.0).abs() < 1e-9 && (s[0].1 - 10.0).abs() < 1e-9);
        assert!((s[1].0 - 90.0).abs() < 1e-9 && (s[1].1 - 5.0).abs() < 1e-9);
    }
}
