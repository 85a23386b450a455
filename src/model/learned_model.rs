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
        self.window_stream_every(1)
    }

    /// [`Self::window_stream`] with a window every `every` of the model's strides (the same
    /// windows, fewer of them: `every` 2 runs the model half as often; 0 is taken as 1).
    pub fn window_stream_every(&self, every: usize) -> WindowStream {
        let a = self.network.architecture();
        let m = &self.metadata;
        let s = &m.preprocessing.standardisation;
        WindowStream::new(a.window, a.in_channels, m.stride.saturating_mul(every.max(1)), m.rate_hz, m.preprocessing.median_filter.kernel, &s.mean, &s.std)
    }
}

/// A model run over a live sample stream: the resampler at the model's rate, the causal window
/// (median, standardisation) and one forward pass per window. Every buffer is allocated here,
/// once; per sample nothing is. The one runner of every navigator that runs a model.
#[derive(Debug, Clone)]
pub struct ModelWindows {
    model: std::sync::Arc<LearnedModel>,
    resampler: crate::signal::resample::Resampler,
    stream: WindowStream,
    input: Vec<f32>,
    /// The forward pass's working memory (made once: no allocation per window).
    scratch: super::kernel::Scratch,
    /// The outputs, zero past the network's `n_out`.
    out: [f32; MAX_OUTPUTS],
}

/// The most outputs a navigation model has ([`super::metadata::OutputSemantics::count`]).
pub const MAX_OUTPUTS: usize = 4;

impl ModelWindows {
    /// A runner for `model` (1 to [`MAX_OUTPUTS`] outputs); refused when the resampler refuses
    /// the model's rate.
    pub fn new(model: std::sync::Arc<LearnedModel>) -> Result<Self, crate::settings::SettingsError> {
        Self::every(model, 1)
    }

    /// [`Self::new`], the model run on every `every`-th of its windows
    /// ([`LearnedModel::window_stream_every`]).
    pub fn every(model: std::sync::Arc<LearnedModel>, every: usize) -> Result<Self, crate::settings::SettingsError> {
        use crate::signal::resample::{Resampler, ResamplerSettings};
        let arch = *model.network().architecture();
        if arch.n_out == 0 || arch.n_out > MAX_OUTPUTS {
            return Err(crate::settings::SettingsError::new("model.n_out", arch.n_out as f64, "a navigation model has 1 to 4 outputs"));
        }
        let resampler = Resampler::new(ResamplerSettings {
            rate_hz: model.metadata().rate_hz,
            with_mag: model.needs_magnetometer(),
            ..ResamplerSettings::default()
        })
        .map_err(|_| crate::settings::SettingsError::new("model.rate_hz", model.metadata().rate_hz, "the resampler refused the model's rate"))?;
        Ok(ModelWindows { stream: model.window_stream_every(every), input: vec![0.0; arch.window * arch.in_channels], scratch: model.network().scratch(), out: [0.0; MAX_OUTPUTS], resampler, model })
    }

    /// The model.
    pub fn model(&self) -> &LearnedModel {
        &self.model
    }

    /// The window stream (its counters, the auxiliary angle's mean over the last window).
    pub fn stream(&self) -> &WindowStream {
        &self.stream
    }

    /// Feeds one accelerometer, gyroscope or magnetometer sample (others are ignored); true when
    /// frames are ready for [`Self::next_window`].
    pub fn push(&mut self, sample: &crate::sample::Sample) -> bool {
        use crate::sample::Sample;
        matches!(sample, Sample::Accel(_) | Sample::Gyro(_) | Sample::Mag(_)) && self.resampler.push(sample)
    }

    /// The next window completed by the frames ready, and the model's outputs on it; `aux_rad`
    /// is attached to those frames (the stream averages it per window). `Some(Err)` when the
    /// forward pass failed (that window is skipped); `None` when no frame is left.
    pub fn next_window(&mut self, aux_rad: f64) -> Option<Result<(super::stream::WindowSpan, [f32; MAX_OUTPUTS]), ModelError>> {
        let mut values = [0.0f64; 9];
        while let Some(f) = self.resampler.pop_frame() {
            values[..3].copy_from_slice(f.accel_mps2.as_slice());
            values[3..6].copy_from_slice(f.gyro_rps.as_slice());
            if let Some(m) = f.mag_ut {
                values[6..].copy_from_slice(m.as_slice());
            }
            if let Some(span) = self.stream.push_frame(f.t_s, &values, aux_rad) {
                self.stream.copy_window(&mut self.input);
                let n = self.model.network().architecture().n_out;
                return Some(self.model.network().run_with(&mut self.scratch, &self.input, &mut self.out[..n]).map(|()| (span, self.out)));
            }
        }
        None
    }
}
