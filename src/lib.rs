//! # inertial-nav
//!
//! Indoor pedestrian navigation from a phone's motion sensors, for the browser (WebAssembly) and
//! for native tools. The pipeline, one module per stage:
//!
//! * [`sample`]: typed samples, frames and units; [`hygiene`]: what a valid sample is;
//!   [`settings`]: the one settings error; [`geo`]: WGS-84 to local east-north; [`wmm`]: the
//!   World Magnetic Model (the declination at a place and time);
//! * [`w3c`]: W3C `devicemotion` / `deviceorientation` events → samples (the browser's units and
//!   axes, converted once, natively tested);
//! * [`io`]: log readers → one time-ordered stream of typed [`sample::Sample`]s;
//! * [`signal`]: streaming filters;
//! * [`attitude`]: Madgwick IMU/MARG orientation;
//! * [`calibration`]: accelerometer, gyroscope and magnetometer calibration from the motion a log starts with;
//! * [`steps`]: step detection;
//! * [`stride`]: step length;
//! * [`heading`]: walking heading per step;
//! * [`position`]: Rho-Theta dead reckoning and the trajectory;
//! * [`foot`]: foot-mounted stages: zero-velocity detection, strapdown, Kalman filter;
//! * [`synthetic`]: a generated walk with exact ground truth;
//! * [`map`]: floor plans (GeoJSON) and the index a map-aided method asks per step;
//! * [`model`]: learning data: windows with labels from the ground truth, the split;
//! * [`nav`]: the navigation layer: every method (handheld, foot-mounted) behind one streaming
//!   contract, [`nav::Navigate`], built from one settings enum, [`nav::NavSettings`];
//! * [`eval`]: all evaluation (landmarks, loop closure, step counts, calibration checks).
//!
//! Modules import only from the modules listed before them (checked by `tests/native/layers.rs`).
//!
//! Frames and units are documented once, in [`sample`]: device frame of Android / W3C
//! DeviceMotion (x right, y up the screen, z out of the screen), navigation frame
//! [`NavFrame::Enu`] (x east, y north, z up; headings counter-clockwise from east).
//!
//! The core has no browser types; `wasm` (compiled for `wasm32` only) is thin glue over it.
//!
//! ```
//! use inertial_nav::{nav::{NavSettings, Navigate, Navigator}, synthetic};
//! let walk = synthetic::default_walk();
//! let mut nav = Navigator::new(&NavSettings::default()).unwrap();
//! for s in &walk.recording.samples {
//!     let _ = nav.push(s);
//! }
//! assert!(nav.state().steps > 0);
//! ```
#![warn(missing_docs)]

pub mod attitude;
pub mod calibration;
pub mod eval;
pub mod floor;
pub mod foot;
pub mod geo;
pub mod heading;
pub mod hygiene;
pub mod io;
pub mod live;
pub mod map;
pub mod model;
pub mod nav;
pub mod position;
pub mod sample;
pub mod settings;
pub mod signal;
pub mod steps;
pub mod stride;
pub mod synthetic;
pub mod view;
pub mod w3c;
pub mod wmm;
#[cfg(not(target_arch = "wasm32"))]
pub mod svg;
#[cfg(target_arch = "wasm32")]
pub mod wasm;

pub use sample::{DeviceFrame, NavFrame};
