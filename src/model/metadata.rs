//! The model's metadata JSON (`training/export.py` writes it beside the weights): what the
//! network expects and means, and the weight file it belongs to. Checked against that file at
//! load time, so that a metadata file of another model is an error, not a silent mismatch.

use serde::Deserialize;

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
    /// What the outputs mean.
    #[serde(default)]
    pub output: OutputInfo,
    /// The weight file it belongs to.
    pub weights: WeightsInfo,
}

/// What a model's outputs mean, and so how a navigation method uses them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum OutputSemantics {
    /// `(cos θ, sin θ)` of the walking heading over the window, counter-clockwise from east in the
    /// training data's truth frame (the thesis's handheld task; method `dl-heading`).
    HeadingCosSin,
    /// Mean horizontal walking velocity over the window, m/s, in the gravity-aligned frame whose
    /// yaw is the device's own forward heading (x forward, y left; method `dl-velocity`).
    VelocityYawFrame,
    /// [`OutputSemantics::VelocityYawFrame`] and, third, the walking speed over the window (the
    /// length of the path over its duration, m/s): the method takes the direction from the
    /// velocity and the length from the speed (method `dl-velocity`).
    VelocitySpeedYawFrame,
    /// [`OutputSemantics::VelocitySpeedYawFrame`] and, fourth, the natural log of the speed's
    /// predicted variance, m²/s² (a variance head trained by a Gaussian negative log-likelihood,
    /// `training/train.py`): `fused-dl` weighs each window's speed by it (method `dl-velocity`).
    VelocitySpeedVarYawFrame,
    /// No navigation meaning (the untrained parity fixture).
    #[default]
    #[serde(other)]
    None,
}

impl OutputSemantics {
    /// How many outputs the network must give for this meaning (`None`: any).
    pub fn count(self) -> Option<usize> {
        // (Keep `model::learned_model::MAX_OUTPUTS` the largest of these.)
        match self {
            OutputSemantics::HeadingCosSin | OutputSemantics::VelocityYawFrame => Some(2),
            OutputSemantics::VelocitySpeedYawFrame => Some(3),
            OutputSemantics::VelocitySpeedVarYawFrame => Some(4),
            OutputSemantics::None => None,
        }
    }
}

/// `output` of the metadata.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct OutputInfo {
    /// Output names, in order.
    #[serde(default)]
    pub names: Vec<String>,
    /// What they mean.
    #[serde(default)]
    pub semantics: OutputSemantics,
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
    /// Centred running median per channel before standardisation.
    #[serde(default)]
    pub median_filter: MedianInfo,
    /// z-score standardisation of each channel.
    pub standardisation: Standardisation,
}

/// `preprocessing.median_filter` of the metadata.
#[derive(Debug, Clone, Copy, Deserialize)]
pub struct MedianInfo {
    /// Samples in the median (odd; 1 = off).
    pub kernel: usize,
}

impl Default for MedianInfo {
    fn default() -> Self {
        MedianInfo { kernel: 1 }
    }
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
        let arch = weights.arch;
        if self.window != arch.window {
            return Err(mismatch("window", self.window, arch.window));
        }
        let c = arch.in_channels;
        if self.channels.len() != c || self.units.len() != c {
            return Err(ModelError::Metadata(format!(
                "{} channels and {} units, the network takes {c}",
                self.channels.len(),
                self.units.len()
            )));
        }
        let s = &self.preprocessing.standardisation;
        if s.mean.len() != c || s.std.len() != c {
            return Err(ModelError::Metadata(format!("standardisation has {} means and {} deviations, expected {c}", s.mean.len(), s.std.len())));
        }
        if s.mean.iter().any(|m| !m.is_finite()) || s.std.iter().any(|d| !(d.is_finite() && *d > 0.0)) {
            return Err(ModelError::Metadata("standardisation: a mean is not finite or a deviation not positive".into()));
        }
        if !(self.rate_hz.is_finite() && (1.0..=1000.0).contains(&self.rate_hz) && (1..=self.window).contains(&self.stride)) {
            return Err(ModelError::Metadata(format!("rate {} Hz, stride {}: not usable (1-1000 Hz, stride 1 to the window)", self.rate_hz, self.stride)));
        }
        let k = self.preprocessing.median_filter.kernel;
        if k == 0 || k.is_multiple_of(2) || k > 63 {
            return Err(ModelError::Metadata(format!("median filter of {k} samples: must be odd, 1 to 63")));
        }
        let expected = if arch.is_thesis() { "thesis-cnn-lstm" } else { "cnn-lstm" };
        if self.architecture.name != expected {
            return Err(mismatch("architecture", &self.architecture.name, expected));
        }
        let known = ["acc_x", "acc_y", "acc_z", "gyro_x", "gyro_y", "gyro_z", "mag_x", "mag_y", "mag_z"];
        // `gyr_x` or `gyro_x`: the sensor's first three letters and the axis.
        let same = |a: &str, b: &str| a.len() >= 5 && a.get(..3) == b.get(..3) && a.get(a.len() - 2..) == b.get(b.len() - 2..);
        if !self.channels.iter().zip(known).all(|(a, b)| same(a, b)) {
            return Err(ModelError::Metadata(format!("channels {:?}: expected them in the order {:?}", self.channels, &known[..c.min(9)])));
        }
        if let Some(n) = self.output.semantics.count() {
            if arch.n_out != n {
                return Err(ModelError::Metadata(format!("output {:?} has {n} values, the network gives {}", self.output.semantics, arch.n_out)));
            }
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
