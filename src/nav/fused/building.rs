//! The building's axis as a measurement of the dominant direction `θ` (modulo 90°): proposed
//! once, when drift elimination first learns `θ` (which then carries the walk's absolute
//! heading, so the correction is one the whole walk shares).

use super::config::BuildingAxisSettings;
use crate::heading::wrap_pi;
use std::f64::consts::FRAC_PI_2;

/// The axis's measurement of `θ`, `h = (θ: 1)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct AxisMeasurement {
    /// The innovation, rad, folded into [−45°, 45°].
    pub innovation_rad: f64,
    /// Its noise variance, rad².
    pub variance: f64,
}

/// The measurement of the dominant direction `theta` (rad, counter-clockwise from east) by
/// the axis set, if one is.
pub(super) fn axis_measurement(s: &BuildingAxisSettings, theta: f64) -> Option<AxisMeasurement> {
    let az_deg = s.azimuth_deg?;
    // θ is counter-clockwise from east: an azimuth `az` is the direction 90° − az.
    let target = FRAC_PI_2 - az_deg.to_radians();
    let y = wrap_pi(target - theta);
    let y = y - (y / FRAC_PI_2).round() * FRAC_PI_2;
    Some(AxisMeasurement { innovation_rad: y, variance: s.sd_deg.to_radians().powi(2) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn any_of_the_four_wall_directions_measures_the_same_axis() {
        assert_eq!(axis_measurement(&BuildingAxisSettings::default(), 0.3), None);
        let theta = 20f64.to_radians();
        for az in [70.0, 160.0, -20.0, 70.0 - 360.0, 72.0] {
            let m = axis_measurement(&BuildingAxisSettings { azimuth_deg: Some(az), sd_deg: 3.0 }, theta).unwrap();
            let want = if az == 72.0 { -2.0 } else { 0.0 };
            assert!((m.innovation_rad.to_degrees() - want).abs() < 1e-9, "{az}: {}", m.innovation_rad.to_degrees());
            assert!((m.variance - 3f64.to_radians().powi(2)).abs() < 1e-15);
        }
    }
}
