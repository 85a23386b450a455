//! Evaluation, all of it: landmark protocols and their statistics ([`landmarks`], [`report`]),
//! walking heading ([`heading`]), distance and step-length calibration ([`distance`],
//! [`stride_calibration`]), step counts ([`step_count`]), foot-mounted loop closure ([`foot_trials`]) and the sensor
//! calibration checks ([`calibration`]). Methods come in as [`crate::nav::NavSettings`]; the
//! whole `inav eval` report is built here ([`report::EvalReport`]).
//!
//! The WebAssembly package keeps only what its replay scores ([`landmarks`]: the landmark errors
//! under the start-pose protocol); the rest is native only (the CLI, the tests, the research).
// cfg on the target, not a feature: no wasm export uses these, and no build needs a flag.
#[cfg(not(target_arch = "wasm32"))]
pub mod calibration;
#[cfg(not(target_arch = "wasm32"))]
pub mod carry_recognition;
#[cfg(not(target_arch = "wasm32"))]
pub mod distance;
#[cfg(not(target_arch = "wasm32"))]
pub mod foot_trials;
#[cfg(not(target_arch = "wasm32"))]
pub mod foot_truth;
#[cfg(not(target_arch = "wasm32"))]
pub mod heading;
pub mod landmarks;
#[cfg(not(target_arch = "wasm32"))]
pub mod report;
#[cfg(not(target_arch = "wasm32"))]
pub mod stats;
#[cfg(not(target_arch = "wasm32"))]
pub mod step_count;
#[cfg(not(target_arch = "wasm32"))]
pub mod stride_calibration;
pub use crate::geo;
pub use landmarks::{evaluate_start_pose, LandmarkError, LandmarkResult, ProtocolError};
#[cfg(not(target_arch = "wasm32"))]
pub use stats::ErrorStats;

#[cfg(not(target_arch = "wasm32"))]
use crate::io::FileError;
#[cfg(not(target_arch = "wasm32"))]
use crate::settings::SettingsError;

/// Why an evaluation could not be done.
#[cfg(not(target_arch = "wasm32"))]
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    /// A file could not be read or parsed.
    #[error(transparent)]
    File(#[from] FileError),
    /// A method's settings are refused.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// The landmark protocol cannot score the trial.
    #[error(transparent)]
    Protocol(#[from] ProtocolError),
    /// The floor plan cannot be used.
    #[error("floor plan: {0}")]
    Plan(#[from] crate::map::PlanError),
    /// The step-length scale could not be calibrated.
    #[error(transparent)]
    Stride(#[from] stride_calibration::StrideCalibrationError),
    /// Too few landmarks for the measure.
    #[error("need at least {need} distinct landmarks, the log has {have}")]
    TooFewLandmarks {
        /// Landmarks the measure needs.
        need: usize,
        /// Landmarks the log has.
        have: usize,
    },
    /// No landmark, so no calibration phase before it.
    #[error("no landmark: the calibration phase is undefined")]
    NoCalibrationPhase,
    /// None of the inputs could be scored.
    #[error("no input could be scored")]
    NothingScored,
    /// An error about one input or method, named.
    #[error("{context}: {source}")]
    Within {
        /// File or method name.
        context: String,
        /// The error.
        source: Box<EvalError>,
    },
}

#[cfg(not(target_arch = "wasm32"))]
impl EvalError {
    /// The same error, prefixed with `context` (a file or method name).
    pub fn within(self, context: &str) -> Self {
        EvalError::Within { context: context.to_string(), source: Box::new(self) }
    }
}
