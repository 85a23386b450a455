//! A synthetic foot-mounted IMU walk with exact ground truth, for tests and demos.
//!
//! The foot stands still, then makes strides: each stride is a stance of `stance_s` (at rest)
//! followed by a swing of `swing_s` in which the foot moves `length_m` along the current walking
//! direction, lifts by up to `lift_m`, and yaws by the stride's `turn_deg` (the walking direction
//! turns with it for the next stride), pitching toes-up by up to `pitch_deg` (a foot rolls in
//! swing: without rotation a detector could not tell a swing with ‖f‖ ≈ g from rest). The swing profile `u(s) = s − sin(2πs)/2π` (s the swing
//! phase in [0, 1]) starts and ends with zero velocity and zero horizontal acceleration. The IMU
//! is mounted with a fixed tilt `mount` (device → foot), the foot's attitude is `Rz(ψ)·Ry(−θ)`
//! (θ the pitch, `(1 − cos 2πs)/2` of its peak); sensors are noise-free: specific force
//! `Rᵀ(a + g·up)` and body rate `mountᵀ(Ry(−θ)ᵀ·ψ̇·z − θ̇·y)`.

use crate::sample::{AccelSample, GyroSample, LogKind, Recording, Sample};
use nalgebra::{UnitQuaternion, Vector3};
use std::f64::consts::PI;

/// One stride: a stance, then a swing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stride {
    /// Horizontal displacement of the foot, m.
    pub length_m: f64,
    /// Yaw of the foot (and of the walking direction) during the swing, degrees, left positive.
    pub turn_deg: f64,
}

/// Settings of the synthetic foot walk.
#[derive(Debug, Clone, PartialEq)]
pub struct FootWalkSettings {
    /// Sample rate, Hz. Default 400 (the x-io logs' rate).
    pub rate_hz: f64,
    /// Standing still before the first and after the last stride, s. Default 2.
    pub stand_s: f64,
    /// Stance duration in a stride, s. Default 0.4.
    pub stance_s: f64,
    /// Swing duration, s. Default 0.6.
    pub swing_s: f64,
    /// Highest foot lift in a swing, m. Default 0.1.
    pub lift_m: f64,
    /// Peak toes-up pitch of the foot in a swing, degrees. Default 30.
    pub pitch_deg: f64,
    /// Gravity, m/s². Default 9.80665.
    pub gravity_mps2: f64,
    /// IMU mounting: rotation device → foot. Default 20° about x then 10° about y.
    pub mount: UnitQuaternion<f64>,
    /// The strides. Default: a 3.6 m square walked counter-clockwise in 12 strides of 1.2 m.
    pub strides: Vec<Stride>,
}

impl Default for FootWalkSettings {
    fn default() -> Self {
        let side = |turn| [Stride { length_m: 1.2, turn_deg: 0.0 }, Stride { length_m: 1.2, turn_deg: 0.0 }, Stride { length_m: 1.2, turn_deg: turn }];
        Self {
            rate_hz: 400.0,
            stand_s: 2.0,
            stance_s: 0.4,
            swing_s: 0.6,
            lift_m: 0.1,
            pitch_deg: 30.0,
            gravity_mps2: 9.806_65,
            mount: UnitQuaternion::from_euler_angles(20f64.to_radians(), 10f64.to_radians(), 0.0),
            strides: [side(90.0), side(90.0), side(90.0), side(90.0)].concat(),
        }
    }
}

/// A synthetic walk and its truth.
#[derive(Debug, Clone)]
pub struct FootWalk {
    /// The IMU samples (accelerometer then gyroscope at each instant).
    pub recording: Recording,
    /// True foot position (ENU, m) at each stance, the start included.
    pub stance_positions_m: Vec<Vector3<f64>>,
    /// Sum of the stride lengths, m.
    pub path_m: f64,
}

/// Generates the walk.
pub fn foot_walk(s: &FootWalkSettings) -> FootWalk {
    let dt = 1.0 / s.rate_hz;
    let g = Vector3::new(0.0, 0.0, s.gravity_mps2);
    let mut samples = Vec::new();
    let mut stance_positions_m = vec![Vector3::zeros()];
    let mut push = |t: f64, (yaw, yaw_rate): (f64, f64), (pitch, pitch_rate): (f64, f64), accel: Vector3<f64>| {
        let b = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -pitch);
        let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * b * s.mount;
        let accel_mps2 = r.inverse() * (accel + g);
        let gyro_rps = s.mount.inverse() * (b.inverse() * Vector3::new(0.0, 0.0, yaw_rate) - Vector3::new(0.0, pitch_rate, 0.0));
        samples.push(Sample::Accel(AccelSample { t_s: t, accel_mps2 }));
        samples.push(Sample::Gyro(GyroSample { t_s: t, gyro_rps }));
    };
    let mut k = 0u64;
    let mut t_end = s.stand_s - s.stance_s;
    let (mut pos, mut heading) = (Vector3::zeros(), 0.0f64);
    let mut path_m = 0.0;
    for st in &s.strides {
        // Stance (the first one merges with the initial standing), then swing.
        let swing_start = t_end + s.stance_s;
        while (k as f64) * dt < swing_start {
            push(k as f64 * dt, (heading, 0.0), (0.0, 0.0), Vector3::zeros());
            k += 1;
        }
        let dir = Vector3::new(heading.cos(), heading.sin(), 0.0);
        let turn = st.turn_deg.to_radians();
        let tsw = s.swing_s;
        while (k as f64) * dt < swing_start + tsw {
            let ph = ((k as f64) * dt - swing_start) / tsw;
            let w = 2.0 * PI * ph;
            let u = ph - w.sin() / (2.0 * PI);
            let du = (1.0 - w.cos()) / tsw;
            let ddu = 2.0 * PI * w.sin() / (tsw * tsw);
            let a = dir * st.length_m * ddu + Vector3::new(0.0, 0.0, 2.0 * PI * PI * s.lift_m * w.cos() / (tsw * tsw));
            let p = s.pitch_deg.to_radians();
            push(k as f64 * dt, (heading + turn * u, turn * du), (p * (1.0 - w.cos()) / 2.0, p * PI * w.sin() / tsw), a);
            k += 1;
        }
        pos += dir * st.length_m;
        heading += turn;
        path_m += st.length_m;
        stance_positions_m.push(pos);
        t_end = swing_start + tsw;
    }
    while (k as f64) * dt < t_end + s.stand_s {
        push(k as f64 * dt, (heading, 0.0), (0.0, 0.0), Vector3::zeros());
        k += 1;
    }
    FootWalk { recording: Recording { samples, kind: LogKind::Synthetic, skipped_lines: 0, truncated: None, bad_lines: 0, first_bad_line: None }, stance_positions_m, path_m }
}
