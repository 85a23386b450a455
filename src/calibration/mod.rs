//! Sensor calibration from the motion a recording starts with: accelerometer bias and scale
//! ([`accel`]), gyroscope bias over a static interval ([`gyro`]), magnetometer hard- and soft-iron
//! correction from an ellipsoid fit ([`mag`]), and the per-trial check of all of them on a log with
//! landmarks ([`crate::eval::calibration`]).
//!
//! Every estimator is streaming with constant memory: `update(sample)` per sample (no allocation),
//! `result()` to read the calibration out, and a calibration value whose `apply` corrects a sample.
//! A `result()` that the data do not support (too little rotation, no static interval, ...) is a
//! typed [`CalibrationError`], never a silently poor calibration.

pub mod accel;

pub mod gyro;
pub mod mag;

/// Why a calibration could not be computed from the data seen so far.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    /// Fewer usable samples than the estimator needs.
    #[error("not enough samples: {have} of the {need} needed")]
    NotEnoughSamples {
        /// Usable samples seen.
        have: u64,
        /// Samples needed.
        need: u64,
    },
    /// The device was not turned enough for the estimate to be determined.
    #[error("insufficient rotation: {0}")]
    InsufficientRotation(String),
    /// The magnetometer samples do not lie on an ellipsoid (the fitted quadric is not one).
    #[error("not an ellipsoid: {0}")]
    NotEllipsoid(String),
    /// No interval was still for long enough.
    #[error("no static interval of at least {min_duration_s} s")]
    NoStaticInterval {
        /// Required duration, s.
        min_duration_s: f64,
    },
    /// A setting is out of its documented range.
    #[error("invalid setting: {0}")]
    InvalidSettings(String),
}

#[cfg(all(test, not(target_arch = "wasm32")))]
mod robustness {
    use super::{accel, gyro, mag};
    use crate::signal::{median::MedianFilter, resample::*};
    use nalgebra::Vector3;
    use proptest::prelude::*;

    fn any_f64() -> impl Strategy<Value = f64> {
        prop_oneof![
            -100.0..100.0f64,
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(-1e200),
            Just(1e300),
            any::<f64>(),
        ]
    }

    proptest! {
        /// Any input, however malformed, is absorbed without a panic and `result()` answers.
        #[test]
        fn estimators_never_panic(xs in proptest::collection::vec((any_f64(), any_f64(), any_f64(), any_f64()), 0..300)) {
            let mut a = accel::AccelCalibrator::new(Default::default());
            let mut g = gyro::StaticDetector::new(gyro::StaticDetectorSettings { min_duration_s: 0.0, ..Default::default() });
            let mut m = mag::MagCalibrator::new(mag::MagCalibratorSettings { min_samples: 10, ..Default::default() });
            let mut r = Resampler::new(ResamplerSettings::default()).unwrap();
            let mut med = MedianFilter::new(5);
            for (i, &(t, x, y, z)) in xs.iter().enumerate() {
                let v = Vector3::new(x, y, z);
                a.update(&v);
                g.update_gyro(t, &v);
                g.update_accel(t, &v);
                m.update(&v);
                let stream = [Stream::Accel, Stream::Gyro, Stream::Mag][i % 3];
                r.push_stream(stream, t, &v);
                while r.pop_frame().is_some() {}
                med.update(x);
            }
            let _ = (a.result(), g.result(), m.result(), med.median());
        }
    }
}
