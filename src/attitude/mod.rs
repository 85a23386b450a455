//! Attitude estimation: the orientation of the device in the navigation frame.
pub mod gating;
pub mod madgwick;
pub use gating::{Gating, GatingSettings};
pub mod stepper;
/// Transitional alias of [`stepper`] for `nav/fused` until it names the new path (remove then).
#[doc(hidden)]
pub use stepper as replay;
pub use madgwick::{Madgwick, MadgwickSettings, MadgwickVariant};
pub use stepper::{AttitudeReplay, AttitudeStepper};
