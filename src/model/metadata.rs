//! The model's metadata JSON (`training/export.py` writes it beside the weights): what the
//! network expects and means, and the weight file it belongs to. Checked against that file at
//! load time, so that a metadata file of another model is an error, not a silent mismatch.

use serde::Deserialize;

use super::arch::{CHANNELS, WINDOW};
use super::error::ModelError;
use super::weights::Weights;

/// The fields of the metadata JSON that the library reads (others are kept in the file for people).
#[derive(Debug, Clone, Deserialize)]
pub struct Metadata {
    /// `status`: e.g. `UNTRAINED PARITY FIXTURE ...` for the shipped fixture.
    pub status: String,
    /// The architecture it describes.
    pub architecture: ArchitectureInfo,
    /// Sample rate of the windows, Hz.
    pub rate_hz: f64,
    /// Timesteps per window.
    pub window: usize,
    /// Steps between successive windows.
    pub stride: usize,
    /// Channel names, in the input's order.
    pub channels: Vec<String>,
    /// Units of each channel.
    pub units: Vec<String>,
    /// Median filter and standardisation applied before the network.
    pub preprocessing: Preprocessing,
    /// The weight file it belongs to.
    pub weights: WeightsInfo,
}

/// `architecture` of the metadata.
#[derive(Debug, Clone, Deserialize)]
pub struct ArchitectureInfo {
    /// `thesis-cnn-lstm`.
    pub name: String,
    /// Outputs of the dense layer.
    pub n_out: usize,
    /// Parameter count, the LSTM's biases folded.
    pub parameters: usize,
}

/// `preprocessing` of the metadata.
#[derive(Debug, Clone, Deserialize)]
pub struct Preprocessing {
    /// z-score standardisation of each channel.
    pub standardisation: Standardisation,
}

/// Per-channel standardisation statistics: `(x - mean) / std`.
#[derive(Debug, Clone, Deserialize)]
pub struct Standardisation {
    /// Mean of each channel.
    pub mean: Vec<f64>,
    /// Standard deviation of each channel.
    pub std: Vec<f64>,
}

/// `weights` of the metadata.
#[derive(Debug, Clone, Deserialize)]
pub struct WeightsInfo {
    /// File name.
    pub file: String,
    /// Size, bytes.
    pub bytes: usize,
    /// CRC-32 of the whole file, 8 lowercase hex digits.
    pub crc32: String,
}

fn mismatch(what: &str, meta: impl std::fmt::Display, weights: impl std::fmt::Display) -> ModelError {
    ModelError::Metadata(format!("{what}: the metadata says {meta}, the weight file has {weights}"))
}

impl Metadata {
    /// Parses the metadata JSON.
    pub fn from_json(json: &str) -> Result<Self, ModelError> {
        serde_json::from_str(json).map_err(|e| ModelError::Metadata(e.to_string()))
    }

    /// Checks the metadata on its own (window, channels, statistics) and against the weight file
    /// (`weights` checked, `bytes` its raw bytes): architecture, output count, size, CRC-32.
    pub fn check(&self, weights: &Weights, bytes: &[u8]) -> Result<(), ModelError> {
        if self.window != WINDOW {
            return Err(mismatch("window", self.window, WINDOW));
        }
        if self.channels.len() != CHANNELS || self.units.len() != CHANNELS {
            return Err(ModelError::Metadata(format!(
                "{} channels and {} units, the network takes {CHANNELS}",
                self.channels.len(),
                self.units.len()
            )));
        }
        let s = &self.preprocessing.standardisation;
        if s.mean.len() != CHANNELS || s.std.len() != CHANNELS {
            return Err(ModelError::Metadata(format!("standardisation has {} means and {} deviations, expected {CHANNELS}", s.mean.len(), s.std.len())));
        }
        if s.mean.iter().any(|m| !m.is_finite()) || s.std.iter().any(|d| !(d.is_finite() && *d > 0.0)) {
            return Err(ModelError::Metadata("standardisation: a mean is not finite or a deviation not positive".into()));
        }
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) || self.stride == 0 {
            return Err(ModelError::Metadata(format!("rate {} Hz, stride {}: not usable", self.rate_hz, self.stride)));
        }
        if self.architecture.name != "thesis-cnn-lstm" {
            return Err(mismatch("architecture", &self.architecture.name, "thesis-cnn-lstm"));
        }
        if self.architecture.n_out != weights.arch.n_out {
            return Err(mismatch("n_out", self.architecture.n_out, weights.arch.n_out));
        }
        if self.architecture.parameters != weights.arch.parameter_count() {
            return Err(mismatch("parameters", self.architecture.parameters, weights.arch.parameter_count()));
        }
        if self.weights.bytes != bytes.len() {
            return Err(mismatch("size", format!("{} bytes", self.weights.bytes), format!("{} bytes", bytes.len())));
        }
        let mut crc = flate2::Crc::new();
        crc.update(bytes);
        let found = format!("{:08x}", crc.sum());
        if found != self.weights.crc32 {
            return Err(mismatch("CRC-32", &self.weights.crc32, found));
        }
        Ok(())
    }
}
