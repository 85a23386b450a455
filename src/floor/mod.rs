//! Floors: which floor the walker is on, from the barometer (relative height) and the steps, or
//! without one from the lift rides the accelerometer shows.
//!
//! [`baro::Altimeter`] turns pressure into a height above the start (barometric formula, spikes
//! and faults refused); [`tracker::FloorTracker`] turns the height into a floor with
//! hysteresis, one [`tracker::FloorChange`] per storey crossed, its kind from the steps taken
//! meanwhile, and follows the weather's slow drift while the walker stays on a floor. Without a
//! barometer, [`lift::LiftDetector`] finds lift rides (their start and stop pulses) and the
//! tracker counts the storeys of each ([`tracker::FloorTracker::ride`]).
//! Measured on the IPIN floor walks: `docs/floors.md`.

pub mod baro;
pub mod lift;
pub mod tracker;

pub use baro::{Altimeter, AltimeterSettings, HeightSample, PressureRejection, PressureRejections};
pub use lift::{LiftDetector, LiftDiagnostics, LiftRide, LiftSettings};
pub use tracker::{FloorChange, FloorChangeKind, FloorSettings, FloorState, FloorTracker};
