//! Learning, beside the navigation stages: the data set builder (windows of resampled, filtered
//! sensor data with labels from the landmarks' ground truth, [`dataset`]), the committed
//! train/validate/test split ([`split`]), and the thesis's CNN-LSTM network: its architecture
//! ([`arch`]), the weight file and its metadata ([`weights`], [`metadata`]), and the forward
//! pass through tract-core ([`network`]); the streaming window ([`stream`]) and a model as a
//! navigation method loads it ([`learned`]).

pub mod arch;
pub mod dataset;
pub mod error;
pub mod learned;
pub mod metadata;
pub mod network;
pub mod split;
pub mod stream;
pub mod weights;
