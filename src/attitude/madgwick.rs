//! Madgwick's gradient-descent orientation filter (Madgwick 2010, "An efficient orientation filter
//! for inertial and inertial/magnetic sensor arrays"), IMU and MARG variants.
//!
//! # Frames and conventions
//! The filter's state `q` rotates device-frame vectors (x right, y up the screen, z out of the
//! screen) into Madgwick's earth frame, in which gravity is along +z and the horizontal magnetic
//! field along +x: **north-west-up** (NWU). [`Madgwick::quaternion_nwu`] returns this raw state,
//! identical to the `ahrs` Python package's `Madgwick` output. Everything else is reported in the
//! project's navigation frame [`crate::NavFrame::Enu`]: `q_enu = Rz(+90°) · q_nwu`.
//! With the IMU variant, yaw has no absolute reference (it starts at the initial attitude).
//!
//! Integration uses the true interval of each sample, not a nominal rate.
//!
//! # Agreement with `ahrs`
//! On the same inputs the state equals `ahrs.filters.Madgwick.updateIMU` / `updateMARG`
//! (ahrs 0.4.0) to rounding (max component difference ~1e-14 over the 41 s x-io short walk, see
//! `tests/native/ahrs_agreement.rs` and `scripts/ahrs_reference.py`). Deliberate differences, none of
//! which occurs in that recording: an all-zero gyroscope still gets the accelerometer/magnetometer
//! correction here (ahrs returns `q` unchanged); dt ≤ 0 or above `max_dt_s` and non-finite inputs
//! are rejected and counted (ahrs integrates or propagates NaN); a sensor-initialised filter
//! takes the sensors' attitude on its first update without integrating the interval before it.
//! Like the original, the correction is evaluated at the previous state against the current
//! measurement, so while turning the state runs up to one sample (ω·dt) ahead.

use nalgebra::{Quaternion, Rotation3, Unit, UnitQuaternion, Vector3};
#[cfg(test)]
use nalgebra::{SMatrix, SVector};
use serde::Serialize;
use crate::settings::{check_open_closed, check_range, SettingsError};

/// Which sensors correct the gyroscope integration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MadgwickVariant {
    /// Accelerometer + gyroscope: roll and pitch corrected, yaw free.
    Imu,
    /// Accelerometer + gyroscope + magnetometer: yaw referenced to magnetic north.
    #[default]
    Marg,
}

/// How the first attitude is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum InitialAttitude {
    /// The identity quaternion (device frame = NWU).
    Identity,
    /// Roll and pitch from the first accelerometer sample, yaw from the first magnetometer sample
    /// (MARG) or zero (IMU).
    #[default]
    Sensors,
    /// As `Sensors`, but yaw from the first magnetometer sample in the IMU variant too: an IMU
    /// filter then holds magnetic north as it was at the start, by the gyroscope alone (the
    /// map-aided method's gyro motion model, `docs/map.md`). The first update waits for a
    /// magnetometer sample for at most [`Madgwick::MAG_WAIT_UPDATES`] updates.
    MagneticYaw,
}

/// Settings of the Madgwick filter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MadgwickSettings {
    /// Gradient-descent gain β, rad/s. Default 0.1 (Madgwick's 0.041 is for a still-mounted
    /// IMU; walking phones need faster correction).
    pub beta: f64,
    /// Variant (sensors used). Default [`MadgwickVariant::Marg`].
    pub variant: MadgwickVariant,
    /// Initial attitude. Default [`InitialAttitude::Sensors`].
    pub initial: InitialAttitude,
    /// Largest accepted sample interval, s; longer gaps are rejected (not integrated). Default 1 s.
    pub max_dt_s: f64,
}

impl Default for MadgwickSettings {
    fn default() -> Self {
        Self { beta: 0.1, variant: MadgwickVariant::Marg, initial: InitialAttitude::Sensors, max_dt_s: 1.0 }
    }
}

impl MadgwickSettings {
    /// Checks the settings: `beta` in [0, 10] rad/s, `max_dt_s` in (0, 60] s.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_range("beta", self.beta, 0.0, 10.0, "must be in [0, 10] rad/s")?;
        check_open_closed("max_dt_s", self.max_dt_s, 0.0, 60.0, "must be in (0, 60] s")
    }
}


/// Counters of what the filter did with its inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct MadgwickDiagnostics {
    /// Updates applied.
    pub updates: u64,
    /// Updates rejected because an input was NaN or infinite.
    pub rejected_non_finite: u64,
    /// Updates rejected because dt was ≤ 0 or above `max_dt_s`.
    pub rejected_dt: u64,
    /// Updates that had no usable accelerometer (zero norm): gyroscope only.
    pub gyro_only: u64,
    /// MARG updates that fell back to IMU because the magnetometer read zero (or was absent).
    pub mag_unusable: u64,
    /// Updates rejected because the integrated state overflowed `f64` (absurdly large inputs).
    pub rejected_overflow: u64,
}

/// Why an update was not applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum UpdateRejected {
    /// An input held NaN or infinity.
    #[error("non-finite input")]
    NonFinite,
    /// dt was not in `(0, max_dt_s]`.
    #[error("sample interval out of range")]
    Dt,
    /// The inputs were finite but so large that the integrated state overflowed.
    #[error("numeric overflow")]
    Overflow,
}

/// Madgwick filter state.
#[derive(Debug, Clone, PartialEq)]
pub struct Madgwick {
    settings: MadgwickSettings,
    q: Quaternion<f64>,
    initialised: bool,
    /// Updates skipped while `MagneticYaw` waits for a magnetometer sample.
    waited: u32,
    diagnostics: MadgwickDiagnostics,
}

/// Rotation taking NWU to ENU coordinates: +90° about up.
fn nwu_to_enu() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2)
}

impl Madgwick {
    /// A filter with `settings`; attitude identity until the first update (or [`Self::set_quaternion_nwu`]).
    pub fn new(settings: MadgwickSettings) -> Self {
        Self {
            settings,
            q: Quaternion::identity(),
            initialised: settings.initial == InitialAttitude::Identity,
            waited: 0,
            diagnostics: MadgwickDiagnostics::default(),
        }
    }

    /// Updates `InitialAttitude::MagneticYaw` waits for a magnetometer sample before it
    /// initialises without one (yaw 0).
    pub const MAG_WAIT_UPDATES: u32 = 200;

    /// Settings in use.
    pub fn settings(&self) -> &MadgwickSettings {
        &self.settings
    }

    /// Sets the state (NWU convention, renormalised) and marks the filter initialised.
    /// A non-finite or zero quaternion is refused ([`UpdateRejected::NonFinite`]), state unchanged.
    pub fn set_quaternion_nwu(&mut self, q: UnitQuaternion<f64>) -> Result<(), UpdateRejected> {
        let q = unit_quaternion(q.quaternion()).ok_or(UpdateRejected::NonFinite)?;
        self.q = q;
        self.initialised = true;
        Ok(())
    }

    /// True once an attitude has been set or estimated.
    pub fn is_initialised(&self) -> bool {
        self.initialised
    }

    /// Raw state: rotation device → NWU (Madgwick's and `ahrs`'s convention).
    pub fn quaternion_nwu(&self) -> UnitQuaternion<f64> {
        // Every assignment of `q` normalises it: not renormalised here, so that tests see the
        // true state.
        UnitQuaternion::new_unchecked(self.q)
    }

    /// Rotation device → ENU.
    pub fn device_to_enu(&self) -> UnitQuaternion<f64> {
        nwu_to_enu() * self.quaternion_nwu()
    }

    /// Euler angles `(roll, pitch, yaw)` of [`Self::device_to_enu`], radians (nalgebra's
    /// x-y-z convention: yaw about up, counter-clockwise from east).
    pub fn euler_enu(&self) -> (f64, f64, f64) {
        self.device_to_enu().euler_angles()
    }

    /// Heading of the device's forward direction, rad, counter-clockwise from east.
    /// See [`forward_heading_rad`].
    pub fn heading_rad(&self) -> f64 {
        forward_heading_rad(&self.device_to_enu())
    }

    /// Acceleration without gravity in ENU, m/s², for a device-frame accelerometer sample.
    pub fn linear_accel_enu(&self, accel_mps2: &Vector3<f64>, gravity_mps2: f64) -> Vector3<f64> {
        self.device_to_enu() * accel_mps2 - Vector3::new(0.0, 0.0, gravity_mps2)
    }

    /// Diagnostics counters.
    pub fn diagnostics(&self) -> &MadgwickDiagnostics {
        &self.diagnostics
    }

    /// One filter step. `mag_ut` is used by the MARG variant when present and non-zero.
    /// On rejection the state is unchanged (bit for bit) and the reason counted.
    ///
    /// A zero angular rate is a measurement like any other: the accelerometer (and magnetometer)
    /// correction is still applied. (The `ahrs` Python package instead returns `q` unchanged when
    /// the gyroscope reads exactly zero; Madgwick's reference C code has no such special case.)
    pub fn update(
        &mut self,
        gyro_rps: &Vector3<f64>,
        accel_mps2: &Vector3<f64>,
        mag_ut: Option<&Vector3<f64>>,
        dt_s: f64,
    ) -> Result<(), UpdateRejected> {
        self.update_with(gyro_rps, Some(accel_mps2), mag_ut, dt_s)
    }

    /// One filter step with the corrections chosen by the caller: `accel_mps2 = None` integrates
    /// the gyroscope only (e.g. while the accelerometer is far from g), `mag_ut = None` makes a
    /// MARG filter do an IMU step (e.g. during a magnetic disturbance).
    pub fn update_with(
        &mut self,
        gyro_rps: &Vector3<f64>,
        accel_mps2: Option<&Vector3<f64>>,
        mag_ut: Option<&Vector3<f64>>,
        dt_s: f64,
    ) -> Result<(), UpdateRejected> {
        let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        if !finite(gyro_rps)
            || accel_mps2.is_some_and(|a| !finite(a))
            || mag_ut.is_some_and(|m| !finite(m))
            || !dt_s.is_finite()
        {
            self.diagnostics.rejected_non_finite += 1;
            return Err(UpdateRejected::NonFinite);
        }
        if dt_s <= 0.0 || dt_s > self.settings.max_dt_s {
            self.diagnostics.rejected_dt += 1;
            return Err(UpdateRejected::Dt);
        }
        // Everything is computed into locals and committed at the end, so that a late rejection
        // (overflow) leaves the state and the counters untouched.
        let accel = accel_mps2.and_then(unit_vector);
        let (mag, mag_unusable) = match (self.settings.variant, mag_ut) {
            (MadgwickVariant::Marg, Some(m)) => match unit_vector(m) {
                Some(u) => (Some(u), false),
                None => (None, true),
            },
            (MadgwickVariant::Marg, None) => (None, true),
            (MadgwickVariant::Imu, _) => (None, false),
        };
        let zero = Vector3::zeros();
        let accel_mps2 = accel_mps2.unwrap_or(&zero);
        if !self.initialised {
            let init_mag = match (self.settings.initial, mag_ut) {
                (InitialAttitude::MagneticYaw, Some(m)) => unit_vector(m),
                _ => mag,
            };
            if self.settings.initial == InitialAttitude::MagneticYaw && init_mag.is_none() && self.waited < Self::MAG_WAIT_UPDATES {
                self.waited += 1;
                return Ok(());
            }
            if let Some(q0) = attitude_from_sensors(accel_mps2, init_mag.as_ref()) {
                // The sensors give the attitude at this sample's time: integrating the interval
                // before it on top would put the state one step ahead (and MARG's yaw correction
                // is slow to remove that).
                self.q = *q0.quaternion();
                self.initialised = true;
                self.diagnostics.mag_unusable += u64::from(mag_unusable);
                self.diagnostics.updates += 1;
                return Ok(());
            }
        }
        let Some(next) = step(&self.q, gyro_rps, accel.as_ref(), mag.as_ref(), self.settings.beta, dt_s) else {
            self.diagnostics.rejected_overflow += 1;
            return Err(UpdateRejected::Overflow);
        };
        self.q = next;
        self.diagnostics.gyro_only += u64::from(accel.is_none());
        self.diagnostics.mag_unusable += u64::from(mag_unusable);
        self.diagnostics.updates += 1;
        Ok(())
    }
}

/// One filter step on plain `f64`s, as Madgwick's own code writes it: `q̇ = ½ q ⊗ ω − β ∇f/|∇f|`,
/// integrated over `dt_s` and normalised. The same arithmetic as [`marg_gradient`] and
/// [`imu_gradient`] (the tests hold the two to 1e-12), without the generic matrix products,
/// which WebAssembly builds at `opt-level = "s"` did not unroll (1.1 µs per update against
/// `ahrs`' 0.57 µs; docs/PERFORMANCE.md). `a` and `m` are unit vectors.
#[inline(always)]
fn step(q: &Quaternion<f64>, g: &Vector3<f64>, a: Option<&Vector3<f64>>, m: Option<&Vector3<f64>>, beta: f64, dt_s: f64) -> Option<Quaternion<f64>> {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    // ½ q ⊗ (0, ω)
    let mut dw = 0.5 * (-x * g.x - y * g.y - z * g.z);
    let mut dx = 0.5 * (w * g.x + y * g.z - z * g.y);
    let mut dy = 0.5 * (w * g.y - x * g.z + z * g.x);
    let mut dz = 0.5 * (w * g.z + x * g.y - y * g.x);
    if let Some(a) = a {
        // Gravity objective and its Jacobian's transpose times it (Madgwick 2010, eqs. 25-26).
        let f1 = 2.0 * (x * z - w * y) - a.x;
        let f2 = 2.0 * (w * x + y * z) - a.y;
        let f3 = 2.0 * (0.5 - x * x - y * y) - a.z;
        let mut s0 = -2.0 * y * f1 + 2.0 * x * f2;
        let mut s1 = 2.0 * z * f1 + 2.0 * w * f2 - 4.0 * x * f3;
        let mut s2 = -2.0 * w * f1 + 2.0 * z * f2 - 4.0 * y * f3;
        let mut s3 = 2.0 * x * f1 + 2.0 * y * f2;
        if let Some(m) = m {
            // Earth-frame reference field (the measured one rotated to earth, its horizontal
            // part on x) and the magnetic objective (eqs. 29-34).
            let (hx, hy, hz) = rotate(w, x, y, z, m);
            let bx = (hx * hx + hy * hy).sqrt();
            let bz = hz;
            let f4 = 2.0 * bx * (0.5 - y * y - z * z) + 2.0 * bz * (x * z - w * y) - m.x;
            let f5 = 2.0 * bx * (x * y - w * z) + 2.0 * bz * (w * x + y * z) - m.y;
            let f6 = 2.0 * bx * (w * y + x * z) + 2.0 * bz * (0.5 - x * x - y * y) - m.z;
            s0 += -2.0 * bz * y * f4 + (-2.0 * bx * z + 2.0 * bz * x) * f5 + 2.0 * bx * y * f6;
            s1 += 2.0 * bz * z * f4 + (2.0 * bx * y + 2.0 * bz * w) * f5 + (2.0 * bx * z - 4.0 * bz * x) * f6;
            s2 += (-4.0 * bx * y - 2.0 * bz * w) * f4 + (2.0 * bx * x + 2.0 * bz * z) * f5 + (2.0 * bx * w - 4.0 * bz * y) * f6;
            s3 += (-4.0 * bx * z + 2.0 * bz * x) * f4 + (-2.0 * bx * w + 2.0 * bz * y) * f5 + 2.0 * bx * x * f6;
        }
        let n = (s0 * s0 + s1 * s1 + s2 * s2 + s3 * s3).sqrt();
        if n > 0.0 {
            let k = beta / n;
            dw -= k * s0;
            dx -= k * s1;
            dy -= k * s2;
            dz -= k * s3;
        }
    }
    unit_quaternion(&Quaternion::new(w + dw * dt_s, x + dx * dt_s, y + dy * dt_s, z + dz * dt_s))
}

/// `v` rotated by the quaternion `(w, x, y, z)` (`q v q*`, as a product of quaternions, so that
/// a quaternion a rounding away from unit rotates as before).
#[inline(always)]
fn rotate(w: f64, x: f64, y: f64, z: f64, v: &Vector3<f64>) -> (f64, f64, f64) {
    // t = q ⊗ (0, v)
    let tw = -x * v.x - y * v.y - z * v.z;
    let tx = w * v.x + y * v.z - z * v.y;
    let ty = w * v.y - x * v.z + z * v.x;
    let tz = w * v.z + x * v.y - y * v.x;
    // t ⊗ q*, q* = (w, −x, −y, −z): the vector part
    (
        -tw * x + tx * w - ty * z + tz * y,
        -tw * y + tx * z + ty * w - tz * x,
        -tw * z - tx * y + ty * x + tz * w,
    )
}

/// `v / |v|`, or `None` for a zero or non-finite vector. Scaled by the largest component first so
/// that huge or tiny (but finite, non-zero) inputs neither overflow nor underflow the norm.
#[inline(always)]
fn unit_vector(v: &Vector3<f64>) -> Option<Vector3<f64>> {
    let n2 = v.x * v.x + v.y * v.y + v.z * v.z;
    // The common case directly; the scaled path below only for norms near the limits of f64.
    if n2.is_finite() && n2 > 1e-200 {
        return Some(v * (1.0 / n2.sqrt()));
    }
    let s = v.amax();
    if !(s.is_finite() && s > 0.0) {
        return None;
    }
    let v = v / s;
    Some(v / v.norm())
}

/// `q / |q|` with the same scaling as [`unit_vector`]; `None` when `q` is zero or not finite.
#[inline(always)]
fn unit_quaternion(q: &Quaternion<f64>) -> Option<Quaternion<f64>> {
    let n2 = q.w * q.w + q.i * q.i + q.j * q.j + q.k * q.k;
    if n2.is_finite() && n2 > 1e-200 {
        return Some(q * (1.0 / n2.sqrt()));
    }
    let s = q.coords.amax();
    if !(s.is_finite() && s > 0.0) {
        return None;
    }
    let q = q / s;
    Some(q / q.norm())
}

pub use crate::sample::forward_heading_rad;

/// Attitude (device → NWU) from one accelerometer and optional magnetometer sample.
pub fn attitude_from_sensors(accel_mps2: &Vector3<f64>, mag_ut: Option<&Vector3<f64>>) -> Option<UnitQuaternion<f64>> {
    let up = unit_vector(accel_mps2)?;
    if let Some(m) = mag_ut.and_then(unit_vector) {
        // Below this |sin| between field and gravity, east is numerically undefined.
        if let Some(east) = m.cross(&up).try_normalize(1e-9) {
            let north = up.cross(&east);
            // Rows of the device → NWU matrix are the NWU axes in device coordinates.
            let r = nalgebra::Matrix3::from_rows(&[north.transpose(), (-east).transpose(), up.transpose()]);
            return Some(UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)));
        }
    }
    UnitQuaternion::rotation_between_axis(&Unit::new_unchecked(up), &Vector3::z_axis())
        .or_else(|| Some(UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)))
}

/// Gradient `Jᵀf` of the gravity objective (Madgwick 2010, eqs. 25-26), order (w, x, y, z): the
/// matrix form of [`step`]'s arithmetic, its reference in the tests.
#[cfg(test)]
fn imu_gradient(q: &Quaternion<f64>, a: &Vector3<f64>) -> SVector<f64, 4> {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let f = Vector3::new(2.0 * (x * z - w * y) - a.x, 2.0 * (w * x + y * z) - a.y, 2.0 * (0.5 - x * x - y * y) - a.z);
    #[rustfmt::skip]
    let j = SMatrix::<f64, 3, 4>::new(
        -2.0 * y, 2.0 * z, -2.0 * w, 2.0 * x,
        2.0 * x, 2.0 * w, 2.0 * z, 2.0 * y,
        0.0, -4.0 * x, -4.0 * y, 0.0,
    );
    j.transpose() * f
}

/// Gradient of the gravity + magnetic objective (Madgwick 2010, eqs. 29-34), order (w, x, y, z):
/// the matrix form of [`step`]'s arithmetic, its reference in the tests.
#[cfg(test)]
fn marg_gradient(q: &Quaternion<f64>, a: &Vector3<f64>, m: &Vector3<f64>) -> SVector<f64, 4> {
    // Earth-frame reference field: the measured field rotated to earth, with its horizontal part on x.
    let h = q * Quaternion::from_imag(*m) * q.conjugate();
    let bx = (h.i * h.i + h.j * h.j).sqrt();
    let bz = h.k;
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let f = SVector::<f64, 6>::from_column_slice(&[
        2.0 * (x * z - w * y) - a.x,
        2.0 * (w * x + y * z) - a.y,
        2.0 * (0.5 - x * x - y * y) - a.z,
        2.0 * bx * (0.5 - y * y - z * z) + 2.0 * bz * (x * z - w * y) - m.x,
        2.0 * bx * (x * y - w * z) + 2.0 * bz * (w * x + y * z) - m.y,
        2.0 * bx * (w * y + x * z) + 2.0 * bz * (0.5 - x * x - y * y) - m.z,
    ]);
    #[rustfmt::skip]
    let j = SMatrix::<f64, 6, 4>::from_row_slice(&[
        -2.0 * y, 2.0 * z, -2.0 * w, 2.0 * x,
        2.0 * x, 2.0 * w, 2.0 * z, 2.0 * y,
        0.0, -4.0 * x, -4.0 * y, 0.0,
        -2.0 * bz * y, 2.0 * bz * z, -4.0 * bx * y - 2.0 * bz * w, -4.0 * bx * z + 2.0 * bz * x,
        -2.0 * bx * z + 2.0 * bz * x, 2.0 * bx * y + 2.0 * bz * w, 2.0 * bx * x + 2.0 * bz * z, -2.0 * bx * w + 2.0 * bz * y,
        2.0 * bx * y, 2.0 * bx * z - 4.0 * bz * x, 2.0 * bx * w - 4.0 * bz * y, 2.0 * bx * x,
    ]);
    j.transpose() * f
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    const G: f64 = 9.81;
    /// Earth field in the device frame for a phone lying flat with its y axis pointing north.
    fn field_flat_north() -> Vector3<f64> {
        Vector3::new(0.0, 20.0, -43.0)
    }

    /// The plain arithmetic of [`step`] against the matrix form of the paper's equations, on
    /// random attitudes, rates and (unit) measurements.
    #[test]
    fn the_plain_step_is_the_matrix_form() {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut r = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..2000 {
            let q = Quaternion::new(r(), r(), r(), r()).normalize();
            let g = Vector3::new(r(), r(), r()) * 3.0;
            let a = Vector3::new(r(), r(), r()).normalize();
            let m = Vector3::new(r(), r(), r()).normalize();
            let (beta, dt) = (0.1, 0.01);
            for mag in [None, Some(&m)] {
                let grad = match mag {
                    Some(m) => marg_gradient(&q, &a, m),
                    None => imu_gradient(&q, &a),
                };
                let g4 = grad / grad.norm();
                let q_dot = 0.5 * q * Quaternion::from_imag(g) - beta * Quaternion::new(g4[0], g4[1], g4[2], g4[3]);
                let want = (q + q_dot * dt).normalize();
                let got = step(&q, &g, Some(&a), mag, beta, dt).unwrap();
                assert!((got.coords - want.coords).amax() < 1e-12, "{got:?} vs {want:?}");
            }
            let want = (q + 0.5 * q * Quaternion::from_imag(g) * dt).normalize();
            assert!((step(&q, &g, None, None, beta, dt).unwrap().coords - want.coords).amax() < 1e-12);
        }
    }

    #[test]
    fn flat_phone_pointing_north_has_heading_90deg_enu() {
        let q = attitude_from_sensors(&Vector3::new(0.0, 0.0, G), Some(&field_flat_north())).unwrap();
        let mut f = Madgwick::new(MadgwickSettings::default());
        f.set_quaternion_nwu(q).unwrap();
        assert!((f.heading_rad().to_degrees() - 90.0).abs() < 1e-9, "{}", f.heading_rad().to_degrees());
    }

    #[test]
    fn rotating_flat_phone_90deg_ccw_about_z_turns_heading_plus_90deg() {
        // Gyro-only integration of +90° about device z (counter-clockwise seen from above).
        let mut f = Madgwick::new(MadgwickSettings { beta: 0.0, variant: MadgwickVariant::Imu, ..Default::default() });
        let a = Vector3::new(0.0, 0.0, G);
        let n = 1000;
        f.update(&Vector3::zeros(), &a, None, 1.0 / n as f64).unwrap(); // initialises from the accelerometer
        let before = f.heading_rad();
        for _ in 0..n {
            f.update(&Vector3::new(0.0, 0.0, FRAC_PI_2), &a, None, 1.0 / n as f64).unwrap();
        }
        let d = crate::heading::wrap_pi(f.heading_rad() - before).to_degrees();
        assert!((d - 90.0).abs() < 1e-3, "{d}"); // first-order integration error only
    }

    /// Earth field (ENU, µT: 20 north, 43 down) seen by a flat, face-up phone whose top (device y)
    /// points at `heading` (rad, counter-clockwise from east).
    fn field_flat_heading(heading: f64) -> Vector3<f64> {
        let device_to_enu = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), heading - FRAC_PI_2);
        device_to_enu.inverse() * Vector3::new(0.0, 20.0, -43.0)
    }

    #[test]
    fn marg_initial_attitude_from_sensors_in_the_four_compass_directions() {
        // East, north, west, south: compass azimuths 90°, 0°, 270°, 180°.
        for heading_deg in [0.0f64, 90.0, 180.0, 270.0] {
            let h = heading_deg.to_radians();
            let a = Vector3::new(0.0, 0.0, G);
            let q = attitude_from_sensors(&a, Some(&field_flat_heading(h))).unwrap();
            let mut f = Madgwick::new(MadgwickSettings::default());
            f.set_quaternion_nwu(q).unwrap();
            let d = crate::heading::wrap_pi(f.heading_rad() - h).to_degrees();
            assert!(d.abs() < 1e-9, "{heading_deg}°: {d}");
            // The same through the filter's own initialisation on its first update: the state is
            // the sensors' attitude at that sample, with no integration on top.
            let mut f = Madgwick::new(MadgwickSettings::default());
            f.update(&Vector3::new(0.0, 0.0, 1.0), &a, Some(&field_flat_heading(h)), 0.01).unwrap();
            let d = crate::heading::wrap_pi(f.heading_rad() - h).to_degrees();
            assert!(d.abs() < 1e-9, "{heading_deg}° via update: {d}");
        }
    }

    #[test]
    fn imu_with_magnetic_yaw_starts_at_the_magnetic_heading_then_ignores_the_field() {
        let a = Vector3::new(0.0, 0.0, G);
        let settings = MadgwickSettings { variant: MadgwickVariant::Imu, initial: InitialAttitude::MagneticYaw, ..Default::default() };
        for heading_deg in [0.0f64, 90.0, 200.0] {
            let h = heading_deg.to_radians();
            let mut f = Madgwick::new(settings);
            // No field yet: it waits, uninitialised, with its state unchanged.
            f.update(&Vector3::zeros(), &a, None, 0.01).unwrap();
            assert!(!f.is_initialised());
            f.update(&Vector3::zeros(), &a, Some(&field_flat_heading(h)), 0.01).unwrap();
            assert!(f.is_initialised());
            let d = crate::heading::wrap_pi(f.heading_rad() - h).to_degrees();
            assert!(d.abs() < 1e-9, "{heading_deg}°: {d}");
            // After the start the field is not used: a field turned by 90° changes nothing.
            for _ in 0..500 {
                f.update(&Vector3::zeros(), &a, Some(&field_flat_heading(h + FRAC_PI_2)), 0.01).unwrap();
            }
            let d = crate::heading::wrap_pi(f.heading_rad() - h).to_degrees();
            assert!(d.abs() < 1e-6, "{heading_deg}° after 5 s of another field: {d}");
        }
        // Without a magnetometer it initialises after the wait, yaw zero as the plain IMU start.
        let mut f = Madgwick::new(settings);
        for _ in 0..=Madgwick::MAG_WAIT_UPDATES {
            f.update(&Vector3::zeros(), &a, None, 0.01).unwrap();
        }
        assert!(f.is_initialised());
        let mut plain = Madgwick::new(MadgwickSettings { variant: MadgwickVariant::Imu, ..Default::default() });
        plain.update(&Vector3::zeros(), &a, None, 0.01).unwrap();
        assert!((f.heading_rad() - plain.heading_rad()).abs() < 1e-12);
    }

    #[test]
    fn marg_flat_phone_rotated_90deg_ccw_from_each_compass_direction() {
        // Gyroscope and magnetometer tell the same story; if their sign conventions disagreed the
        // filter would end between them, far from +90°.
        let (beta, n) = (0.1, 1000);
        let dt = 1.0 / n as f64;
        for heading_deg in [0.0f64, 90.0, 180.0, 270.0] {
            let h0 = heading_deg.to_radians();
            let a = Vector3::new(0.0, 0.0, G);
            let mut f = Madgwick::new(MadgwickSettings { beta, ..Default::default() });
            f.update(&Vector3::zeros(), &a, Some(&field_flat_heading(h0)), dt).unwrap(); // initialises
            for k in 1..=n {
                let h = h0 + FRAC_PI_2 * k as f64 / n as f64;
                f.update(&Vector3::new(0.0, 0.0, FRAC_PI_2), &a, Some(&field_flat_heading(h)), dt).unwrap();
            }
            let d = crate::heading::wrap_pi(f.heading_rad() - h0).to_degrees();
            // Madgwick's step evaluates the correction at the previous state against the current
            // measurement, so with consistent data the state settles up to one sample ahead,
            // ω·dt (the same in `ahrs` and Madgwick's reference code). On top: gyro-only
            // integration error < 1e-3° (test above), and the normalised correction step chatters
            // by up to 2·β·dt rad of rotation, which a tilt error turns into up to √2 times as
            // much heading of the forward vector y − z.
            let lead_rad = FRAC_PI_2 * dt;
            let tol_deg = (lead_rad + std::f64::consts::SQRT_2 * 2.0 * beta * dt).to_degrees() + 1e-3;
            assert!((d - 90.0).abs() < tol_deg, "from {heading_deg}°: turned {d}° (tolerance {tol_deg}°)");
        }
    }

    #[test]
    fn marg_converges_to_the_magnetic_heading() {
        // Identity start: device y points west (heading 180°). The field says y points north (90°).
        let mut f = Madgwick::new(MadgwickSettings { beta: 0.5, initial: InitialAttitude::Identity, ..Default::default() });
        assert!((f.heading_rad().to_degrees() - 180.0).abs() < 1e-9);
        for _ in 0..10_000 {
            f.update(&Vector3::zeros(), &Vector3::new(0.0, 0.0, G), Some(&field_flat_north()), 0.01).unwrap();
        }
        // The correction step is normalised, so the state chatters by up to 2·β·dt rad around the fix.
        let chatter_deg = (2.0 * 0.5 * 0.01f64).to_degrees();
        assert!((f.heading_rad().to_degrees() - 90.0).abs() <= chatter_deg, "{}", f.heading_rad().to_degrees());
    }

    #[test]
    fn rejects_bad_input_and_keeps_state() {
        let mut f = Madgwick::new(MadgwickSettings::default());
        let a = Vector3::new(0.0, 0.0, G);
        f.update(&Vector3::zeros(), &a, None, 0.01).unwrap();
        let q = f.quaternion_nwu();
        let unusable = f.diagnostics().mag_unusable;
        assert_eq!(f.update(&Vector3::new(f64::NAN, 0.0, 0.0), &a, None, 0.01), Err(UpdateRejected::NonFinite));
        assert_eq!(f.update(&Vector3::zeros(), &a, None, 0.0), Err(UpdateRejected::Dt));
        assert_eq!(f.update(&Vector3::zeros(), &a, None, 5.0), Err(UpdateRejected::Dt));
        assert_eq!(f.quaternion_nwu(), q);
        // All-zero magnetometer: IMU update, counted.
        f.update(&Vector3::zeros(), &a, Some(&Vector3::zeros()), 0.01).unwrap();
        assert_eq!(f.diagnostics().mag_unusable, unusable + 1);
        assert_eq!(f.diagnostics().rejected_dt, 2);
    }

    #[test]
    fn linear_acceleration_removes_gravity() {
        let f = Madgwick::new(MadgwickSettings { initial: InitialAttitude::Identity, ..Default::default() });
        let lin = f.linear_accel_enu(&Vector3::new(0.0, 0.0, G), G);
        assert!(lin.norm() < 1e-12);
    }
}
