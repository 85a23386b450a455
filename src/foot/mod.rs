//! Foot-mounted stages: an IMU on the shoe, integrated between zero-velocity (stance) phases.
//!
//! * [`detector`]: stance detection (SHOE / GLRT, or the thesis's magnitude detector);
//! * [`strapdown`]: the thesis method: strapdown in motion, velocity reset in stance
//!   (optionally with the x-io linear velocity drift removal);
//! * [`eskf`]: a zero-velocity-aided 15-state error-state Kalman filter (OpenShoe design) that
//!   also corrects attitude and sensor biases, with RTS smoothing for whole logs;
//! * [`hde`]: heuristic drift elimination: straight strides pulled toward the walk's dominant
//!   directions (a yaw measurement for the filter);
//! * [`synthetic_walk`]: a generated stride walk with exact truth.
//!
//! The stages are wired into a navigation method by [`crate::nav::foot_tracker::FootTracker`].
//!
//! Frames: the IMU's own frame (whatever the logger uses) and ENU with an arbitrary yaw: without
//! a magnetometer the initial heading is unknown, so the first attitude only levels the IMU
//! (minimal rotation from the mean specific force to up). Positions start at the origin.

pub mod detector;
pub mod eskf;
pub mod hde;
pub mod strapdown;
pub mod synthetic_walk;

pub use detector::{DetectorKind, ZuptDetector, ZuptSettings};
pub use eskf::{Eskf, EskfSettings};
pub use hde::{FootHde, FootHdeSettings};
pub use strapdown::{ResetStrapdown, StrapdownSettings};
