pub mod arch;
pub mod error;
pub mod metadata;
pub mod network;
pub mod weights;
