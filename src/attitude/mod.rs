//! Attitude estimation: the orientation of the device in the navigation frame.
pub mod madgwick;
pub use madgwick::{Madgwick, MadgwickSettings, MadgwickVariant};
