//! The one error of loading and running a model.

/// Why a model could not be loaded or run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// The file ends before the part named.
    #[error("weights truncated: {what} needs {needed} bytes, the file has {found}")]
    Truncated {
        /// The part cut off.
        what: &'static str,
        /// Bytes needed to hold it.
        needed: usize,
        /// Bytes in the file.
        found: usize,
    },
    /// The header is not a weight file of this format, or names something this reader refuses.
    #[error("weights header: {0}")]
    Header(String),
    /// The data section's CRC-32 differs from the one in the header.
    #[error("weights corrupted: CRC-32 of the data is {found}, the header says {expected}")]
    Corrupted {
        /// CRC-32 in the header.
        expected: String,
        /// CRC-32 of the data read.
        found: String,
    },
    /// A tensor of the architecture is not in the file.
    #[error("weights: tensor {0} missing")]
    MissingTensor(&'static str),
    /// A tensor's shape is not the architecture's.
    #[error("weights: tensor {name} has shape {found:?}, the architecture needs {expected:?}")]
    Shape {
        /// The tensor.
        name: &'static str,
        /// The architecture's shape.
        expected: Vec<usize>,
        /// The file's shape.
        found: Vec<usize>,
    },
    /// The metadata JSON is malformed, or disagrees with the weight file.
    #[error("model metadata: {0}")]
    Metadata(String),
    /// The input window has the wrong number of values, or a value that is not finite.
    #[error("model input: {0}")]
    Input(String),
    /// tract refused to build or run the graph (an internal error: the file was checked first).
    #[error("model graph: {0}")]
    Graph(String),
    /// The engine asked for is not in this build (tract without the `tract` feature).
    #[error("model engine {0}: not in this build (the `tract` feature)")]
    EngineUnavailable(&'static str),
}
