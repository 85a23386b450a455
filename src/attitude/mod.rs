//! Attitude estimation: the orientation of the device in the navigation frame.
pub mod gating;
pub mod madgwick;
pub use gating::{Gating, GatingSettings};
pub mod stepper;
pub use madgwick::{Madgwick, MadgwickSettings, MadgwickVariant};
pub use stepper::{AttitudeReplay, AttitudeStepper};
