//! Floors: which floor the walker is on, from the barometer (relative height) and the steps.
//!
//! Two stages: [`baro::Altimeter`] turns pressure into a height above the start (barometric
//! formula, spikes and faults refused); [`tracker::FloorTracker`] turns the height into a floor
//! with hysteresis, one [`tracker::FloorChange`] per storey crossed, its kind from the steps
//! taken meanwhile, and follows the weather's slow drift while the walker stays on a floor.
//! Measured on the IPIN floor walks: `docs/floors.md`.

pub mod baro;
pub mod tracker;

pub use baro::{Altimeter, AltimeterSettings, HeightSample, PressureRejection, PressureRejections};
pub use tracker::{FloorChange, FloorChangeKind, FloorSettings, FloorState, FloorTracker};
