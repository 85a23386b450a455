//! The thesis method: strapdown integration during motion only, velocity reset at zero velocity.
//!
//! Attitude comes from [`Madgwick`] (IMU variant) with its accelerometer correction applied in
//! stance only: in swing the specific force is far from gravity and would tilt the estimate, so
//! there the filter integrates the gyroscope alone. In motion
//! `v(t) = v(t−1) + (q·a(t) − g)·dt`, `p(t) = p(t−1) + v(t)·dt`; at the first stance sample the
//! velocity is reset to zero.
//!
//! Optionally (the x-io Gait-Tracking method) the velocity left at the end of a motion interval
//! is taken as drift growing linearly over the interval, and its integral removed from the
//! position. Done at the first stance sample, from two running sums, it needs no look-ahead:
//! stride end positions are exactly those of the offline method, only the points inside a
//! stride (already emitted) keep the drift.
//!
//! The gyroscope bias is learnt while standing still (as x-io's `FusionOffset` does): after
//! `bias_min_stance_s` of continuous stance, the rate is low-passed into the bias estimate with
//! time constant `bias_tau_s`.

use crate::attitude::madgwick::{InitialAttitude, Madgwick, MadgwickSettings, MadgwickVariant};
use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;
use crate::settings::{check_open_closed, check_range, SettingsError};

/// Settings of the zero-velocity-reset strapdown.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StrapdownSettings {
    /// Attitude filter. Default: Madgwick IMU variant, β = 0.1 rad/s (the crate's default gain).
    pub attitude: MadgwickSettings,
    /// Remove the linear velocity drift of each motion interval (x-io method). Default true.
    pub remove_velocity_drift: bool,
    /// Continuous stance needed before the gyroscope bias is learnt, s. Default 1 (longer than a
    /// walking stance, ≤ 0.6 s: only standing still teaches the bias).
    pub bias_min_stance_s: f64,
    /// Time constant of the gyroscope bias low-pass, s. Default 7.96 (x-io `FusionOffset`'s
    /// 0.02 Hz cut-off).
    pub bias_tau_s: f64,
    /// Gravity magnitude, m/s². Default 9.80665 (standard gravity).
    pub gravity_mps2: f64,
}

impl Default for StrapdownSettings {
    fn default() -> Self {
        Self {
            attitude: MadgwickSettings {
                beta: 0.1,
                variant: MadgwickVariant::Imu,
                initial: InitialAttitude::Identity,
                max_dt_s: 1.0,
            },
            remove_velocity_drift: true,
            bias_min_stance_s: 1.0,
            bias_tau_s: 1.0 / (2.0 * std::f64::consts::PI * 0.02),
            gravity_mps2: 9.806_65,
        }
    }
}

impl StrapdownSettings {
    /// Checks the settings (the attitude filter's, positive times, gravity 1-20 m/s²).
    pub fn validate(&self) -> Result<(), SettingsError> {
        self.attitude.validate().map_err(|e| e.within("attitude"))?;
        check_range("bias_min_stance_s", self.bias_min_stance_s, 0.0, 3600.0, "must be in [0, 3600] s")?;
        check_open_closed("bias_tau_s", self.bias_tau_s, 0.0, 3600.0, "must be in (0, 3600] s")?;
        check_range("gravity_mps2", self.gravity_mps2, 1.0, 20.0, "must be in [1, 20] m/s²")
    }
}


/// Zero-velocity-reset strapdown state.
#[derive(Debug, Clone, PartialEq)]
pub struct ResetStrapdown {
    settings: StrapdownSettings,
    attitude: Madgwick,
    position_m: Vector3<f64>,
    velocity_mps: Vector3<f64>,
    gyro_bias_rps: Vector3<f64>,
    stance_s: f64,
    moving: bool,
    /// Motion interval so far: duration T and Σ (t_i − t_0)·dt_i.
    motion_s: f64,
    ramp_sum_s2: f64,
}

impl ResetStrapdown {
    /// At the origin, at rest, with attitude `device_to_enu`.
    pub fn new(settings: StrapdownSettings, device_to_enu: UnitQuaternion<f64>) -> Self {
        let mut attitude = Madgwick::new(settings.attitude);
        // Madgwick's state is device → NWU; NWU = Rz(−90°)·ENU.
        let enu_to_nwu = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -std::f64::consts::FRAC_PI_2);
        // A non-finite attitude is refused; the filter then initialises from its first samples.
        let _ = attitude.set_quaternion_nwu(enu_to_nwu * device_to_enu);
        Self {
            settings,
            attitude,
            position_m: Vector3::zeros(),
            velocity_mps: Vector3::zeros(),
            gyro_bias_rps: Vector3::zeros(),
            stance_s: 0.0,
            moving: false,
            motion_s: 0.0,
            ramp_sum_s2: 0.0,
        }
    }

    /// One IMU sample (device frame, finite, `dt_s > 0`) with the detector's decision.
    pub fn step(&mut self, accel_mps2: &Vector3<f64>, gyro_rps: &Vector3<f64>, dt_s: f64, stance: bool) {
        let s = self.settings;
        let w = gyro_rps - self.gyro_bias_rps;
        if stance {
            // Madgwick only rejects non-finite input and bad intervals, both excluded upstream.
            let _ = self.attitude.update(&w, accel_mps2, None, dt_s);
            if self.moving {
                if s.remove_velocity_drift && self.motion_s > 0.0 {
                    self.position_m -= self.velocity_mps * (self.ramp_sum_s2 / self.motion_s);
                }
                self.moving = false;
                self.stance_s = 0.0;
            }
            self.velocity_mps = Vector3::zeros();
            self.stance_s += dt_s;
            if self.stance_s >= s.bias_min_stance_s && s.bias_tau_s > 0.0 {
                let k = (dt_s / s.bias_tau_s).min(1.0);
                self.gyro_bias_rps += (gyro_rps - self.gyro_bias_rps) * k;
            }
        } else {
            let _ = self.attitude.update(&w, &Vector3::zeros(), None, dt_s);
            if !self.moving {
                self.moving = true;
                self.motion_s = 0.0;
                self.ramp_sum_s2 = 0.0;
            }
            let a = self.attitude.device_to_enu() * accel_mps2 - Vector3::new(0.0, 0.0, s.gravity_mps2);
            self.velocity_mps += a * dt_s;
            self.position_m += self.velocity_mps * dt_s;
            self.motion_s += dt_s;
            self.ramp_sum_s2 += self.motion_s * dt_s;
        }
    }

    /// Position, ENU, m.
    pub fn position_m(&self) -> Vector3<f64> {
        self.position_m
    }

    /// Velocity, ENU, m/s.
    pub fn velocity_mps(&self) -> Vector3<f64> {
        self.velocity_mps
    }

    /// Attitude, device → ENU.
    pub fn device_to_enu(&self) -> UnitQuaternion<f64> {
        self.attitude.device_to_enu()
    }

    /// Gyroscope bias estimate, rad/s.
    pub fn gyro_bias_rps(&self) -> Vector3<f64> {
        self.gyro_bias_rps
    }
}
