//! A trained model as a navigation method uses it: the network, its metadata (checked against
//! it), and what its outputs mean. Loaded once, shared (`Arc`) by every navigator that runs it.

use super::error::ModelError;
use super::metadata::{Metadata, OutputSemantics};
use super::network::Network;
use super::stream::WindowStream;
use super::weights::Weights;

/// A checked, runnable model with its metadata.
#[derive(Debug, Clone)]
pub struct LearnedModel {
    network: Network,
    metadata: Metadata,
}

impl LearnedModel {
    /// Reads the weight file and its metadata JSON (both needed: the metadata says how to
    /// preprocess the inputs and what the outputs mean), checks them against each other and
    /// builds the network. Any fault is a [`ModelError`] naming it.
    pub fn load(weights: &[u8], metadata_json: &str) -> Result<Self, ModelError> {
        let w = Weights::from_bytes(weights)?;
        let metadata = Metadata::from_json(metadata_json)?;
        metadata.check(&w, weights)?;
        Ok(LearnedModel { network: Network::new(&w)?, metadata })
    }

    /// The network.
    pub fn network(&self) -> &Network {
        &self.network
    }

    /// The metadata.
    pub fn metadata(&self) -> &Metadata {
        &self.metadata
    }

    /// What the outputs mean.
    pub fn semantics(&self) -> OutputSemantics {
        self.metadata.output.semantics
    }

    /// Whether the model needs the magnetometer (9 channels).
    pub fn needs_magnetometer(&self) -> bool {
        self.network.architecture().in_channels > 6
    }

    /// A window stream with this model's window, stride, rate, median and standardisation.
    pub fn window_stream(&self) -> WindowStream {
        let a = self.network.architecture();
        let m = &self.metadata;
        let s = &m.preprocessing.standardisation;
        WindowStream::new(a.window, a.in_channels, m.stride, m.rate_hz, m.preprocessing.median_filter.kernel, &s.mean, &s.std)
    }
}
