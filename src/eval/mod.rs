//! Accuracy evaluation against ground truth: landmark errors and their statistics.
pub mod distance;
pub mod geo;
pub mod heading;
pub mod landmarks;
pub mod report;
pub mod stats;
pub use landmarks::{evaluate_start_pose, LandmarkError, LandmarkResult};
pub use stats::ErrorStats;
