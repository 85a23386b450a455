//! Magnetometer hard-iron offset and soft-iron matrix from an ellipsoid fit over a rotation.
//!
//! A magnetometer turned through all directions in a constant field reads points on an ellipsoid
//! `(m − c)ᵀ A (m − c) = 1`: the hard-iron offset `c` moves its centre, soft iron and scale errors
//! shear it (`A` symmetric positive definite). The fit is algebraic least squares of a general
//! quadric `a x² + b y² + c z² + 2d xy + 2e xz + 2f yz + 2g x + 2h y + 2i z + j = 0`: with
//! `D(m) = [x², y², z², 2xy, 2xz, 2yz, 2x, 2y, 2z, 1]` it minimises `vᵀ S v` over unit vectors
//! `v`, `S = Σ D Dᵀ`, i.e. `v` is the eigenvector of the smallest eigenvalue of `S` (nalgebra's
//! symmetric eigen decomposition). Only the 10×10 matrix `S` is accumulated, so memory is constant
//! however long the rotation. Coordinates are shifted by the first sample and divided by
//! `scale_ut` before they enter `S` so that its entries have similar magnitudes (conditioning).
//!
//! The correction is `m' = W (m − c)` with `W = B·A^{1/2}` (symmetric square root) and
//! `B = det(A)^{−1/6}`: it maps the ellipsoid onto a sphere of radius `B`, the fitted field
//! strength (the geometric mean of the semi-axes; `det W = 1`, so volume is preserved).
//!
//! A fit is rejected when the quadric is not an ellipsoid (`A` not definite, or an imaginary one),
//! when the samples lie too far off it or its field strength is implausible (see the settings),
//! or when the rotation covered too few directions: the covariance of the *corrected* samples has
//! eigenvalues `λ₁ ≤ λ₂ ≤ λ₃`, and `λ₁/λ₃` is 1 for uniform coverage of the sphere, 0.25 for a
//! uniformly covered hemisphere, 0.1 for a 60° cap and 0 for a turn about one axis (a circle,
//! through which infinitely many ellipsoids pass).

use super::CalibrationError;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use serde::Serialize;

/// Settings of [`MagCalibrator`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MagCalibratorSettings {
    /// Coordinate scale for conditioning, µT. Default 50 µT (the order of the Earth's field);
    /// it changes only rounding, not the fit.
    pub scale_ut: f64,
    /// Fewest samples for a fit. Default 100 (2 s at 50 Hz; the quadric has 9 degrees of freedom).
    pub min_samples: u64,
    /// Smallest accepted ratio `λ₁/λ₃` of the corrected samples' covariance eigenvalues (see the
    /// module docs). Default 0.1: at least the spread of a uniformly covered 60° cap, a quarter
    /// of the sphere's area.
    pub min_spread_ratio: f64,
    /// Accepted range of the fitted field strength `B`, µT. Default (11, 100): the Earth's field is
    /// 22–67 µT anywhere on Earth; the range allows ±50 % for indoor steel, beyond which the fit
    /// is of something other than a field seen through a turning sensor.
    pub field_range_ut: (f64, f64),
    /// Largest accepted RMS of `|m'|²/B² − 1` over the fitted samples (see [`MagFit`]). Default
    /// 0.2, about 10 % RMS radius error: samples further off one ellipsoid were not taken in one
    /// constant field (a disturbance nearby, or the phone's own magnetometer recalibration during
    /// the rotation), and their fit corrects nothing.
    pub max_radius_sq_rms_rel: f64,
    /// Readings with a component beyond this magnitude are rejected, µT. Default 10 000 µT
    /// (10 mT): twice the range of phone magnetometers (±4.9 mT); it also keeps the normal
    /// equations far from overflow.
    pub max_abs_ut: f64,
}

impl Default for MagCalibratorSettings {
    fn default() -> Self {
        Self { scale_ut: 50.0, min_samples: 100, min_spread_ratio: 0.1, field_range_ut: (11.0, 100.0), max_radius_sq_rms_rel: 0.2, max_abs_ut: 1e4 }
    }
}

/// Magnetometer correction `m' = soft_iron · (m − hard_iron)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MagCalibration {
    /// Hard-iron offset (the ellipsoid's centre), µT.
    pub hard_iron_ut: Vector3<f64>,
    /// Soft-iron correction `W` (symmetric, determinant 1).
    pub soft_iron: Matrix3<f64>,
    /// Fitted field strength `B` (radius of the corrected sphere), µT.
    pub field_ut: f64,
}

impl MagCalibration {
    /// The identity correction.
    pub fn identity() -> Self {
        Self { hard_iron_ut: Vector3::zeros(), soft_iron: Matrix3::identity(), field_ut: f64::NAN }
    }
    /// Corrects one reading, µT.
    pub fn apply(&self, mag_ut: &Vector3<f64>) -> Vector3<f64> {
        self.soft_iron * (mag_ut - self.hard_iron_ut)
    }
}

/// A fit and how well the data support it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MagFit {
    /// The correction.
    pub calibration: MagCalibration,
    /// `λ₁/λ₃` of the corrected samples' covariance (coverage, see the module docs).
    pub spread_ratio: f64,
    /// RMS of `(|m'|² / B² − 1)` over the samples: about twice the relative RMS radius error.
    pub radius_sq_rms_rel: f64,
    /// Samples used.
    pub samples: u64,
}

/// Counters of the calibrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct MagCalibratorDiagnostics {
    /// Samples accumulated.
    pub samples: u64,
    /// Samples rejected because a component was NaN or infinite (or the sums would overflow).
    pub rejected_non_finite: u64,
    /// Samples rejected because a component exceeded `max_abs_ut`.
    pub rejected_out_of_range: u64,
}

/// Streaming ellipsoid fit: accumulates the normal equations, solves on [`Self::result`].
#[derive(Debug, Clone, PartialEq)]
pub struct MagCalibrator {
    settings: MagCalibratorSettings,
    origin_ut: Option<Vector3<f64>>,
    /// `Σ D Dᵀ` in conditioned coordinates.
    s: SMatrix<f64, 10, 10>,
    /// `Σ u` and `Σ u uᵀ` (conditioned coordinates) for the coverage check.
    sum_u: Vector3<f64>,
    sum_uu: Matrix3<f64>,
    diagnostics: MagCalibratorDiagnostics,
}

impl MagCalibrator {
    /// A calibrator with `settings`.
    pub fn new(settings: MagCalibratorSettings) -> Self {
        Self {
            settings,
            origin_ut: None,
            s: SMatrix::zeros(),
            sum_u: Vector3::zeros(),
            sum_uu: Matrix3::zeros(),
            diagnostics: MagCalibratorDiagnostics::default(),
        }
    }

    /// Settings in use.
    pub fn settings(&self) -> &MagCalibratorSettings {
        &self.settings
    }

    /// Counters so far.
    pub fn diagnostics(&self) -> &MagCalibratorDiagnostics {
        &self.diagnostics
    }

    fn scale(&self) -> f64 {
        let s = self.settings.scale_ut;
        if s.is_finite() && s > 0.0 { s } else { MagCalibratorSettings::default().scale_ut }
    }

    /// Adds one reading (µT, device frame). Non-finite readings are counted and ignored.
    pub fn update(&mut self, mag_ut: &Vector3<f64>) {
        if !mag_ut.iter().all(|v| v.is_finite()) {
            self.diagnostics.rejected_non_finite += 1;
            return;
        }
        if mag_ut.amax() > self.settings.max_abs_ut {
            self.diagnostics.rejected_out_of_range += 1;
            return;
        }
        let origin = *self.origin_ut.get_or_insert(*mag_ut);
        let u = (mag_ut - origin) / self.scale();
        let (x, y, z) = (u.x, u.y, u.z);
        let d = SVector::<f64, 10>::from([x * x, y * y, z * z, 2.0 * x * y, 2.0 * x * z, 2.0 * y * z, 2.0 * x, 2.0 * y, 2.0 * z, 1.0]);
        let s = self.s + d * d.transpose();
        let uu = self.sum_uu + u * u.transpose();
        // An absurd reading (say 1e150 µT) would overflow the sums; the eigen solver must never
        // see a non-finite matrix.
        if !(s.iter().all(|v| v.is_finite()) && uu.iter().all(|v| v.is_finite())) {
            self.diagnostics.rejected_non_finite += 1;
            return;
        }
        self.s = s;
        self.sum_uu = uu;
        self.sum_u += u;
        self.diagnostics.samples += 1;
    }

    /// The fit, or why the data do not support one.
    pub fn result(&self) -> Result<MagFit, CalibrationError> {
        let n = self.diagnostics.samples;
        let need = self.settings.min_samples.max(10);
        if n < need {
            return Err(CalibrationError::NotEnoughSamples { have: n, need });
        }
        let origin = self.origin_ut.unwrap_or_else(Vector3::zeros);
        let scale = self.scale();
        let eig = self.s.symmetric_eigen();
        let (i_min, lambda_min) = eig
            .eigenvalues
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map(|(i, l)| (i, *l))
            .ok_or_else(|| CalibrationError::NotEllipsoid("no eigenvalues".into()))?;
        let v: SVector<f64, 10> = eig.eigenvectors.column(i_min).into_owned();
        let mut m = Matrix3::new(v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2]);
        let mut lin = Vector3::new(v[6], v[7], v[8]);
        let mut j = v[9];
        let me = m.symmetric_eigen();
        if me.eigenvalues.iter().all(|l| *l < 0.0) {
            // The eigenvector's sign is arbitrary: make the quadratic part positive.
            m = -m;
            lin = -lin;
            j = -j;
        } else if !me.eigenvalues.iter().all(|l| *l > 0.0) {
            return Err(CalibrationError::NotEllipsoid(format!(
                "quadric's quadratic part has eigenvalues of both signs or zero: {:?}",
                me.eigenvalues.as_slice()
            )));
        }
        let m_inv = m
            .try_inverse()
            .ok_or_else(|| CalibrationError::NotEllipsoid("singular quadratic part".into()))?;
        let c = -(m_inv * lin);
        let k = (c.transpose() * m * c)[0] - j;
        if !(k.is_finite() && k > 0.0) {
            return Err(CalibrationError::NotEllipsoid(format!("imaginary ellipsoid (k = {k:.3e})")));
        }
        // Conditioned coordinates: (u − c)ᵀ A (u − c) = 1 with A = M/k; back in µT A_m = A/scale².
        let a = m / k;
        let ae = a.symmetric_eigen();
        let sqrt_a = ae.eigenvectors * Matrix3::from_diagonal(&ae.eigenvalues.map(f64::sqrt)) * ae.eigenvectors.transpose();
        let det_a_m = ae.eigenvalues.iter().product::<f64>() / scale.powi(6);
        let field_ut = det_a_m.powf(-1.0 / 6.0);
        let soft_iron = sqrt_a * (field_ut / scale);
        let hard_iron_ut = origin + c * scale;
        let (lo, hi) = self.settings.field_range_ut;
        if !(field_ut.is_finite() && field_ut >= lo && field_ut <= hi) {
            return Err(CalibrationError::NotEllipsoid(format!(
                "fitted field {field_ut:.1} µT outside [{lo}, {hi}] µT"
            )));
        }
        // Coverage: covariance of the corrected samples (a linear map of the raw covariance).
        let nf = n as f64;
        let mean_u = self.sum_u / nf;
        let cov_u = self.sum_uu / nf - mean_u * mean_u.transpose();
        let cov = sqrt_a * cov_u * sqrt_a.transpose();
        let ce = cov.symmetric_eigen().eigenvalues;
        let (l1, l3) = (ce.min(), ce.max());
        let spread_ratio = if l3 > 0.0 { (l1 / l3).max(0.0) } else { 0.0 };
        if spread_ratio.is_nan() || spread_ratio < self.settings.min_spread_ratio {
            return Err(CalibrationError::InsufficientRotation(format!(
                "magnetometer direction spread λ₁/λ₃ = {spread_ratio:.3} below {}",
                self.settings.min_spread_ratio
            )));
        }
        // Σ (D·v/k)² = λ_min/k²: the mean squared deviation of (u−c)ᵀA(u−c) from 1.
        let radius_sq_rms_rel = (lambda_min.max(0.0) / nf).sqrt() / k;
        if radius_sq_rms_rel.is_nan() || radius_sq_rms_rel > self.settings.max_radius_sq_rms_rel {
            return Err(CalibrationError::NotEllipsoid(format!(
                "samples off the fitted ellipsoid: RMS of |m'|²/B² − 1 = {radius_sq_rms_rel:.3} above {}",
                self.settings.max_radius_sq_rms_rel
            )));
        }
        Ok(MagFit {
            calibration: MagCalibration { hard_iron_ut, soft_iron, field_ut },
            spread_ratio,
            radius_sq_rms_rel,
            samples: n,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;
    use rand::{Rng, SeedableRng};

    /// Directions spread over the sphere (a Fibonacci lattice), optionally limited to a cap.
    fn directions(n: usize, min_z: f64) -> Vec<Vector3<f64>> {
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        (0..n)
            .map(|i| {
                let z = 1.0 - (1.0 - min_z) * (i as f64 + 0.5) / n as f64;
                let r = (1.0 - z * z).sqrt();
                let phi = golden * i as f64;
                Vector3::new(r * phi.cos(), r * phi.sin(), z)
            })
            .collect()
    }

    fn distortion() -> (Matrix3<f64>, Vector3<f64>) {
        let rot = Rotation3::from_euler_angles(0.3, -0.2, 0.7);
        let soft = rot.matrix() * Matrix3::from_diagonal(&Vector3::new(1.2, 0.9, 1.05)) * rot.matrix().transpose();
        (soft, Vector3::new(25.0, -40.0, 12.0))
    }

    #[test]
    fn recovers_sphere_from_distorted_rotation() {
        let (soft, hard) = distortion();
        let field = 45.0;
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let mut c = MagCalibrator::new(MagCalibratorSettings::default());
        let raw: Vec<Vector3<f64>> = directions(2000, -1.0)
            .into_iter()
            .map(|d| soft * d * field + hard + Vector3::from_fn(|_, _| rng.gen_range(-0.3..0.3)))
            .collect();
        for m in &raw {
            c.update(m);
        }
        let fit = c.result().unwrap();
        assert!((fit.calibration.hard_iron_ut - hard).norm() < 0.2, "{:?}", fit.calibration.hard_iron_ut);
        // det(soft) = 1.134: the fitted field is the volume-equivalent radius field·det^{1/3}.
        let expect = field * soft.determinant().powf(1.0 / 3.0);
        assert!((fit.calibration.field_ut - expect).abs() < 0.2, "{} vs {expect}", fit.calibration.field_ut);
        let worst = raw
            .iter()
            .map(|m| (fit.calibration.apply(m).norm() / fit.calibration.field_ut - 1.0).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.02, "{worst}");
        assert!(fit.spread_ratio > 0.9 && fit.radius_sq_rms_rel < 0.02, "{fit:?}");
        assert!((fit.calibration.soft_iron.determinant() - 1.0).abs() < 1e-9);
    }

    #[test]
    fn rejects_single_axis_turn_and_small_cap() {
        let (soft, hard) = distortion();
        let mut c = MagCalibrator::new(MagCalibratorSettings::default());
        for i in 0..500 {
            let a = i as f64 * 0.05;
            c.update(&(soft * Vector3::new(a.cos(), a.sin(), 0.3) * 45.0 + hard));
        }
        assert!(c.result().is_err(), "{:?}", c.result());
        let mut cap = MagCalibrator::new(MagCalibratorSettings::default());
        for d in directions(1000, 0.9) {
            cap.update(&(soft * d * 45.0 + hard));
        }
        assert!(matches!(cap.result(), Err(CalibrationError::InsufficientRotation(_))), "{:?}", cap.result());
    }

    #[test]
    fn rejects_non_ellipsoid_and_bad_input() {
        let mut c = MagCalibrator::new(MagCalibratorSettings::default());
        // Points on a hyperboloid of one sheet x² + y² − z² = 1 (scaled to 40 µT).
        for i in 0..400 {
            let (a, h) = (i as f64 * 0.37, (i % 20) as f64 / 10.0 - 1.0);
            let r = (1.0 + h * h).sqrt();
            c.update(&(Vector3::new(r * a.cos(), r * a.sin(), h) * 40.0));
        }
        c.update(&Vector3::new(f64::NAN, 0.0, 0.0));
        c.update(&Vector3::new(1e200, 0.0, 0.0));
        assert_eq!((c.diagnostics().rejected_non_finite, c.diagnostics().rejected_out_of_range), (1, 1));
        assert!(matches!(c.result(), Err(CalibrationError::NotEllipsoid(_))), "{:?}", c.result());
        assert!(matches!(
            MagCalibrator::new(MagCalibratorSettings::default()).result(),
            Err(CalibrationError::NotEnoughSamples { .. })
        ));
    }
}
