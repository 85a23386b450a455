//! Zero-velocity-aided error-state Kalman filter for a foot-mounted IMU (the OpenShoe / pyshoe
//! design: Nilsson, Skog, Händel et al., "Foot-mounted INS for everybody", IPIN 2012;
//! Wagstaff, Peretroukhin, Kelly, "Improving foot-mounted inertial navigation through real-time
//! motion classification", IPIN 2017).
//!
//! Nominal state: position and velocity in ENU, attitude `q` (device → ENU), accelerometer and
//! gyroscope biases. Error state (15): `[δp, δv, ε, δb_a, δb_g]`, with the attitude error ε in
//! the navigation frame (`R_true = exp([ε]×)·R̂`). Between measurements the nominal state is
//! integrated (strapdown) and the error covariance propagated with the linearised model
//!
//! ```text
//! δṗ = δv,   δv̇ = −[R̂(f − b̂_a)]× ε − R̂ δb_a,   ε̇ = −R̂ δb_g,   δḃ = noise.
//! ```
//!
//! In stance the filter applies the zero-velocity pseudo-measurement (ZUPT, `v = 0`) and,
//! optionally, the zero-angular-rate one (ZARU, `ω − b_g = 0`); the correction is injected into
//! the nominal state and the error reset to zero. With `estimate_biases = false` the bias states
//! stay at zero with zero variance: the 9-state filter. Fixed-size `nalgebra` matrices: constant
//! memory, no allocation per sample.

use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};
use serde::Serialize;
use crate::settings::{check_open_closed, check_range, SettingsError};

/// Number of error states.
pub const N: usize = 15;
/// Error-state vector.
pub type ErrorState = SVector<f64, N>;
/// Error-state covariance (and transition) matrix.
pub type Covariance = SMatrix<f64, N, N>;

/// Settings of the error-state Kalman filter. Defaults are OpenShoe's published filter settings
/// unless noted (they model a consumer MEMS IMU on a shoe; the process noise is deliberately
/// larger than the datasheet white noise, to cover vibration and model errors).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EskfSettings {
    /// Accelerometer process noise, standard deviation per sample, m/s². Default 0.5 (OpenShoe).
    pub sigma_accel_mps2: f64,
    /// Gyroscope process noise, standard deviation per sample, rad/s. Default 0.5°/s (OpenShoe).
    pub sigma_gyro_rps: f64,
    /// Accelerometer bias random walk, m/s² per √s. Default 1e-4 (a slowly drifting MEMS bias).
    pub accel_bias_walk: f64,
    /// Gyroscope bias random walk, rad/s per √s. Default 1e-5 (≈ 0.0006°/s per √s).
    pub gyro_bias_walk: f64,
    /// Zero-velocity measurement noise, m/s. Default 0.01 (OpenShoe).
    pub sigma_zupt_mps: f64,
    /// Apply the zero-angular-rate measurement as well when standing still (see
    /// `zaru_min_stance_s`). Default true: with zero-velocity updates alone the gyroscope bias
    /// about the vertical is unobservable (so is yaw), and the filter lets model errors steer
    /// that bias state; standing still pins it (docs/accuracy.md, "Foot-mounted").
    pub zaru: bool,
    /// Continuous stance after which the foot counts as standing still and zero angular rate is
    /// assumed, s (0: every stance sample). Default 1 (longer than a walking stance, in which the
    /// foot still rolls).
    pub zaru_min_stance_s: f64,
    /// Zero-angular-rate measurement noise, rad/s. Default 0.5°/s (the gyroscope process noise:
    /// a foot in stance still rolls a little).
    pub sigma_zaru_rps: f64,
    /// Let the zero-velocity updates of walking stances correct the gyroscope bias, as
    /// OpenShoe's filter does. Default true. False holds the bias as a consider state in walking
    /// stances (learnt only standing still, by the zero-angular-rate updates; docs/foot.md).
    pub walking_gyro_bias: bool,
    /// Estimate the accelerometer and gyroscope biases (15 states) or not (9 states). Default true.
    pub estimate_biases: bool,
    /// Initial position standard deviation, m. Default 1e-5 (OpenShoe).
    pub init_sigma_pos_m: f64,
    /// Initial velocity standard deviation, m/s. Default 1e-5 (OpenShoe).
    pub init_sigma_vel_mps: f64,
    /// Initial attitude standard deviation (each axis), rad. Default 0.1° (OpenShoe).
    pub init_sigma_att_rad: f64,
    /// Initial accelerometer bias standard deviation, m/s². Default 0.3 (OpenShoe).
    pub init_sigma_accel_bias_mps2: f64,
    /// Initial gyroscope bias standard deviation, rad/s. Default 0.3°/s (OpenShoe).
    pub init_sigma_gyro_bias_rps: f64,
    /// Gravity magnitude, m/s². Default 9.80665 (standard gravity).
    pub gravity_mps2: f64,
}

impl Default for EskfSettings {
    fn default() -> Self {
        Self {
            sigma_accel_mps2: 0.5,
            sigma_gyro_rps: 0.5_f64.to_radians(),
            accel_bias_walk: 1e-4,
            gyro_bias_walk: 1e-5,
            sigma_zupt_mps: 0.01,
            zaru: true,
            zaru_min_stance_s: 1.0,
            sigma_zaru_rps: 0.5_f64.to_radians(),
            walking_gyro_bias: true,
            estimate_biases: true,
            init_sigma_pos_m: 1e-5,
            init_sigma_vel_mps: 1e-5,
            init_sigma_att_rad: 0.1_f64.to_radians(),
            init_sigma_accel_bias_mps2: 0.3,
            init_sigma_gyro_bias_rps: 0.3_f64.to_radians(),
            gravity_mps2: 9.806_65,
        }
    }
}

impl EskfSettings {
    /// Checks the settings: noises and initial uncertainties positive and finite (random walks
    /// may be 0), gravity 1-20 m/s².
    pub fn validate(&self) -> Result<(), SettingsError> {
        let positive = [
            ("sigma_accel_mps2", self.sigma_accel_mps2),
            ("sigma_gyro_rps", self.sigma_gyro_rps),
            ("sigma_zupt_mps", self.sigma_zupt_mps),
            ("sigma_zaru_rps", self.sigma_zaru_rps),
            ("init_sigma_pos_m", self.init_sigma_pos_m),
            ("init_sigma_vel_mps", self.init_sigma_vel_mps),
            ("init_sigma_att_rad", self.init_sigma_att_rad),
            ("init_sigma_accel_bias_mps2", self.init_sigma_accel_bias_mps2),
            ("init_sigma_gyro_bias_rps", self.init_sigma_gyro_bias_rps),
        ];
        for (name, v) in positive {
            check_open_closed(name, v, 0.0, 1e6, "must be a positive number (at most 1e6)")?;
        }
        check_range("accel_bias_walk", self.accel_bias_walk, 0.0, 1e6, "must be in [0, 1e6]")?;
        check_range("gyro_bias_walk", self.gyro_bias_walk, 0.0, 1e6, "must be in [0, 1e6]")?;
        check_range("zaru_min_stance_s", self.zaru_min_stance_s, 0.0, 3600.0, "must be in [0, 3600] s")?;
        check_range("gravity_mps2", self.gravity_mps2, 1.0, 20.0, "must be in [1, 20] m/s²")
    }
}


/// The nominal (whole) navigation state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Nominal {
    /// Position, ENU, m.
    pub position_m: Vector3<f64>,
    /// Velocity, ENU, m/s.
    pub velocity_mps: Vector3<f64>,
    /// Attitude: rotation device → ENU.
    pub attitude: UnitQuaternion<f64>,
    /// Accelerometer bias, device frame, m/s².
    pub accel_bias_mps2: Vector3<f64>,
    /// Gyroscope bias, device frame, rad/s.
    pub gyro_bias_rps: Vector3<f64>,
}

impl Nominal {
    /// Adds an error-state correction (first order; the attitude error on the left, in ENU).
    pub fn inject(&mut self, dx: &ErrorState) {
        self.position_m += dx.fixed_rows::<3>(0);
        self.velocity_mps += dx.fixed_rows::<3>(3);
        self.attitude = UnitQuaternion::from_scaled_axis(dx.fixed_rows::<3>(6).into_owned()) * self.attitude;
        self.accel_bias_mps2 += dx.fixed_rows::<3>(9);
        self.gyro_bias_rps += dx.fixed_rows::<3>(12);
    }
}

/// What one time step needs to rebuild its transition matrix (kept for the smoother).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearisation {
    /// Attitude matrix (device → ENU) the step resolved the specific force with.
    pub rotation: Matrix3<f64>,
    /// Bias-corrected specific force rotated to ENU, m/s².
    pub force_enu_mps2: Vector3<f64>,
    /// Step interval, s.
    pub dt_s: f64,
}

/// The filter.
#[derive(Debug, Clone, PartialEq)]
pub struct Eskf {
    settings: EskfSettings,
    x: Nominal,
    p: Covariance,
    last_lin: Option<Linearisation>,
    last_correction: ErrorState,
    updates: u64,
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    v.cross_matrix()
}

impl Eskf {
    /// A filter at the origin, at rest, with attitude `attitude` (device → ENU) and zero biases.
    pub fn new(settings: EskfSettings, attitude: UnitQuaternion<f64>) -> Self {
        let s = settings;
        let mut d = ErrorState::zeros();
        let sig = [
            s.init_sigma_pos_m,
            s.init_sigma_vel_mps,
            s.init_sigma_att_rad,
            if s.estimate_biases { s.init_sigma_accel_bias_mps2 } else { 0.0 },
            if s.estimate_biases { s.init_sigma_gyro_bias_rps } else { 0.0 },
        ];
        for (b, v) in sig.iter().enumerate() {
            d.fixed_rows_mut::<3>(3 * b).fill(v * v);
        }
        Self {
            settings,
            x: Nominal {
                position_m: Vector3::zeros(),
                velocity_mps: Vector3::zeros(),
                attitude,
                accel_bias_mps2: Vector3::zeros(),
                gyro_bias_rps: Vector3::zeros(),
            },
            p: Covariance::from_diagonal(&d),
            last_lin: None,
            last_correction: ErrorState::zeros(),
            updates: 0,
        }
    }

    /// Settings in use.
    pub fn settings(&self) -> &EskfSettings {
        &self.settings
    }

    /// Nominal state.
    pub fn nominal(&self) -> &Nominal {
        &self.x
    }

    /// Error-state covariance.
    pub fn covariance(&self) -> &Covariance {
        &self.p
    }

    /// Linearisation of the last propagation (for the smoother).
    pub fn last_linearisation(&self) -> Option<&Linearisation> {
        self.last_lin.as_ref()
    }

    /// Correction injected by the last measurement update of the current step (zero when none).
    pub fn last_correction(&self) -> &ErrorState {
        &self.last_correction
    }

    /// Measurement updates applied.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Transition matrix `F = I + A·dt` of one step.
    pub fn transition(lin: &Linearisation) -> Covariance {
        let dt = lin.dt_s;
        let mut f = Covariance::identity();
        f.fixed_view_mut::<3, 3>(0, 3).copy_from(&(Matrix3::identity() * dt));
        f.fixed_view_mut::<3, 3>(3, 6).copy_from(&(-skew(&lin.force_enu_mps2) * dt));
        f.fixed_view_mut::<3, 3>(3, 9).copy_from(&(-lin.rotation * dt));
        f.fixed_view_mut::<3, 3>(6, 12).copy_from(&(-lin.rotation * dt));
        f
    }

    /// Process noise of one step (diagonal).
    pub fn process_noise(&self, dt_s: f64) -> Covariance {
        let s = &self.settings;
        let b = if s.estimate_biases { 1.0 } else { 0.0 };
        let q = [
            0.0,
            (s.sigma_accel_mps2 * dt_s).powi(2),
            (s.sigma_gyro_rps * dt_s).powi(2),
            b * s.accel_bias_walk.powi(2) * dt_s,
            b * s.gyro_bias_walk.powi(2) * dt_s,
        ];
        let mut d = ErrorState::zeros();
        for (k, v) in q.iter().enumerate() {
            d.fixed_rows_mut::<3>(3 * k).fill(*v);
        }
        Covariance::from_diagonal(&d)
    }

    /// Strapdown step with one IMU sample (specific force m/s², rate rad/s, device frame) over
    /// `dt_s`, and covariance propagation. Inputs are assumed finite and `dt_s > 0`.
    pub fn propagate(&mut self, accel_mps2: &Vector3<f64>, gyro_rps: &Vector3<f64>, dt_s: f64) {
        // The sample closes the interval: rotate first, then resolve the specific force with the
        // attitude at the sample's time (pairing it with the attitude at the interval's start
        // lags the tilt by one sample, a velocity error a zero-velocity update then misreads).
        let w = (gyro_rps - self.x.gyro_bias_rps) * dt_s;
        self.x.attitude *= UnitQuaternion::from_scaled_axis(w);
        let r = self.x.attitude.to_rotation_matrix().into_inner();
        let f_enu = r * (accel_mps2 - self.x.accel_bias_mps2);
        let a = f_enu - Vector3::new(0.0, 0.0, self.settings.gravity_mps2);
        self.x.position_m += self.x.velocity_mps * dt_s + 0.5 * a * dt_s * dt_s;
        self.x.velocity_mps += a * dt_s;
        let lin = Linearisation { rotation: r, force_enu_mps2: f_enu, dt_s };
        let f = Self::transition(&lin);
        self.p = f * self.p * f.transpose() + self.process_noise(dt_s);
        self.last_lin = Some(lin);
        self.last_correction = ErrorState::zeros();
    }

    /// Stance update: zero velocity, and zero angular rate (with the sample's measured rate
    /// `gyro_rps`) when enabled and `standing` still. Returns the injected correction.
    pub fn zero_velocity_update(&mut self, gyro_rps: &Vector3<f64>, standing: bool) -> ErrorState {
        let s = self.settings;
        let dx = if s.zaru && standing && s.estimate_biases {
            let mut h = SMatrix::<f64, 6, N>::zeros();
            h.fixed_view_mut::<3, 3>(0, 3).fill_with_identity();
            h.fixed_view_mut::<3, 3>(3, 12).fill_with_identity();
            let mut y = SVector::<f64, 6>::zeros();
            y.fixed_rows_mut::<3>(0).copy_from(&(-self.x.velocity_mps));
            y.fixed_rows_mut::<3>(3).copy_from(&(gyro_rps - self.x.gyro_bias_rps));
            let mut rd = SVector::<f64, 6>::zeros();
            rd.fixed_rows_mut::<3>(0).fill(s.sigma_zupt_mps.powi(2));
            rd.fixed_rows_mut::<3>(3).fill(s.sigma_zaru_rps.powi(2));
            self.correct(&h, &y, &SMatrix::from_diagonal(&rd))
        } else {
            let mut h = SMatrix::<f64, 3, N>::zeros();
            h.fixed_view_mut::<3, 3>(0, 3).fill_with_identity();
            self.correct_masked(&h, &(-self.x.velocity_mps), &(Matrix3::identity() * s.sigma_zupt_mps.powi(2)), !s.walking_gyro_bias)
        };
        self.last_correction = dx;
        dx
    }

    /// Yaw measurement: the navigation-frame yaw error `ε_z` observed as `residual_rad` (true
    /// minus estimated heading) with standard deviation `sigma_rad` (heuristic drift
    /// elimination). Through the covariance it also corrects the vertical gyroscope bias.
    /// Returns the injected correction (zero for a non-finite input).
    pub fn heading_update(&mut self, residual_rad: f64, sigma_rad: f64) -> ErrorState {
        if !(residual_rad.is_finite() && sigma_rad.is_finite() && sigma_rad > 0.0) {
            return ErrorState::zeros();
        }
        let mut h = SMatrix::<f64, 1, N>::zeros();
        h[(0, 8)] = 1.0;
        let dx = self.correct(&h, &SVector::<f64, 1>::new(residual_rad), &SMatrix::<f64, 1, 1>::new(sigma_rad * sigma_rad));
        self.last_correction += dx;
        dx
    }

    /// Kalman update with a linear measurement of the error state (Joseph form), injection and
    /// reset. A singular innovation covariance skips the update.
    fn correct<const M: usize>(
        &mut self,
        h: &SMatrix<f64, M, N>,
        y: &SVector<f64, M>,
        r: &SMatrix<f64, M, M>,
    ) -> ErrorState {
        self.correct_masked(h, y, r, false)
    }

    /// [`Self::correct`], with the gyroscope bias held as a consider state when
    /// `consider_gyro_bias` (a Schmidt update: its gain rows are zero, so the bias keeps its
    /// value while its covariance and correlations stay consistent; the Joseph form holds for
    /// any gain).
    fn correct_masked<const M: usize>(
        &mut self,
        h: &SMatrix<f64, M, N>,
        y: &SVector<f64, M>,
        r: &SMatrix<f64, M, M>,
        consider_gyro_bias: bool,
    ) -> ErrorState {
        let pht = self.p * h.transpose();
        let s = h * pht + r;
        let Some(chol) = s.cholesky() else { return ErrorState::zeros() };
        // K = P Hᵀ S⁻¹ = (S⁻¹ H P)ᵀ, S symmetric.
        let mut k = chol.solve(&pht.transpose()).transpose();
        if consider_gyro_bias {
            k.fixed_rows_mut::<3>(12).fill(0.0);
        }
        let dx = k * y;
        let ikh = Covariance::identity() - k * h;
        let p = ikh * self.p * ikh.transpose() + k * r * k.transpose();
        self.p = 0.5 * (p + p.transpose());
        self.x.inject(&dx);
        self.updates += 1;
        dx
    }
}

/// One filter step as the smoother needs it: the filtered (posterior) state and covariance
/// after the step, the step's linearisation, and the correction injected at it.
#[derive(Debug, Clone, PartialEq)]
pub struct SmootherRecord {
    /// Time of the step, s.
    pub t_s: f64,
    /// Posterior nominal state.
    pub nominal: Nominal,
    /// Posterior covariance.
    pub covariance: Covariance,
    /// Linearisation of the propagation into this step.
    pub linearisation: Linearisation,
    /// Correction injected at this step (zero outside stance).
    pub correction: ErrorState,
}

/// Rauch-Tung-Striebel smoothing of a recorded filter run, in error-state form: with
/// `C_k = P_k F_{k+1}ᵀ (P⁻_{k+1})⁻¹` and `e` the smoothed error about the posterior nominal
/// state, `e_k = C_k (e_{k+1} + δ_{k+1})`, `e_last = 0` (the smoothed end equals the filtered end).
/// Returns the smoothed nominal states (one allocation, per log). `settings` must be the run's.
pub fn rts_smooth(records: &[SmootherRecord], settings: &EskfSettings) -> Vec<Nominal> {
    let mut out: Vec<Nominal> = records.iter().map(|r| r.nominal).collect();
    let Some(last) = records.len().checked_sub(1) else { return out };
    let noise = Eskf::new(*settings, UnitQuaternion::identity());
    let mut e = ErrorState::zeros();
    for k in (0..last).rev() {
        let next = &records[k + 1];
        let f = Eskf::transition(&next.linearisation);
        let pk = &records[k].covariance;
        let p_prior = f * pk * f.transpose() + noise.process_noise(next.linearisation.dt_s);
        // C = P_k Fᵀ P⁻⁻¹ = (P⁻⁻¹ F P_k)ᵀ. Bias states without variance (9-state runs) make P⁻
        // singular: regularise the diagonal at the scale of f64 rounding.
        let mut reg = p_prior;
        let scale = p_prior.diagonal().max().max(f64::MIN_POSITIVE);
        for i in 0..N {
            reg[(i, i)] += scale * 1e-15;
        }
        let Some(chol) = reg.cholesky() else {
            e = ErrorState::zeros();
            continue;
        };
        let c = chol.solve(&(f * pk)).transpose();
        e = c * (e + next.correction);
        out[k].inject(&e);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn at_rest_the_filter_stays_put_and_learns_the_gyro_bias_with_zaru() {
        let g = 9.806_65;
        let bias = Vector3::new(0.002, -0.003, 0.004);
        let s = EskfSettings { zaru: true, ..Default::default() };
        let mut f = Eskf::new(s, UnitQuaternion::identity());
        for _ in 0..4000 {
            f.propagate(&Vector3::new(0.0, 0.0, g), &bias, 0.0025);
            f.zero_velocity_update(&bias, true);
        }
        assert!(f.nominal().position_m.norm() < 1e-4, "{}", f.nominal().position_m);
        assert!((f.nominal().gyro_bias_rps - bias).norm() < 1e-4, "{}", f.nominal().gyro_bias_rps);
    }

    #[test]
    fn a_considered_gyro_bias_is_learnt_standing_and_held_in_walking_stances() {
        let g = 9.806_65;
        let bias = Vector3::new(0.002, -0.003, 0.004);
        let run = |walking_gyro_bias: bool| {
            let s = EskfSettings { walking_gyro_bias, ..Default::default() };
            let mut f = Eskf::new(s, UnitQuaternion::identity());
            for _ in 0..2000 {
                f.propagate(&Vector3::new(0.0, 0.0, g), &bias, 0.005);
                f.zero_velocity_update(&bias, true);
            }
            let learnt = f.nominal().gyro_bias_rps;
            // A swing with a wrong rate, then walking stances: the velocity residual is the
            // model's error, and only the default lets it move the bias.
            for _ in 0..100 {
                f.propagate(&Vector3::new(0.5, 0.0, g), &Vector3::new(0.0, 0.3, 0.0), 0.005);
            }
            for _ in 0..20 {
                f.propagate(&Vector3::new(0.0, 0.0, g), &bias, 0.005);
                f.zero_velocity_update(&bias, false);
            }
            (learnt, f.nominal().gyro_bias_rps)
        };
        let (learnt, held) = run(false);
        assert!((learnt - bias).norm() < 2e-4, "{learnt}");
        assert_eq!(held, learnt);
        let (learnt, moved) = run(true);
        assert!((learnt - bias).norm() < 2e-4, "{learnt}");
        assert!((moved - learnt).norm() > 1e-5, "{moved} {learnt}");
    }
}
