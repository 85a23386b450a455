//! Learning: the data set builder (windows of resampled, filtered sensor data with labels from
//! the landmarks' ground truth, [`dataset`]) and the committed train/validate/test split
//! ([`split`]).

pub mod dataset;
pub mod split;
