//! The thesis's network, described: the layers, the shape of every tensor of its weight file, and
//! the parameter count.
//!
//! Input `[batch, 200 timesteps, 9 channels]` (accelerometer, gyroscope, magnetometer;
//! median-filtered and z-score standardised upstream); four 1-D convolutions of kernel 2, channels
//! 9 → 9 → 18 → 36 → 72, ELU after each, the length kept at 200 by one zero step padded on the
//! **left** of each (causal: output step `t` sees input steps `t - 1` and `t`, so the network runs
//! on a stream without looking ahead); dropout 0.25 (the identity at inference); one LSTM of 100
//! units; a dense layer from the LSTM's last hidden state.
//!
//! The LSTM's two bias vectors (PyTorch's `bias_ih` and `bias_hh`) are folded into one, as the
//! thesis counts them: with 2 outputs, 76,503 parameters (75,966 weights + 537 biases); PyTorch
//! counts 76,903 (400 more). `training/thesis_model.py` is the same network in PyTorch.
//!
//! The same family with other inputs ([`Architecture::cnn_lstm`]): `in_channels` inputs (6 for
//! the browser's accelerometer and gyroscope) and an average pooling of `pool` steps after the
//! convolutions, so that the LSTM sees `window / pool` steps (the generalising model: pool 4, 50
//! LSTM steps; the thesis's network has no pooling).

/// Timesteps per window.
pub const WINDOW: usize = 200;
/// Input channels: accelerometer x, y, z; gyroscope x, y, z; magnetometer x, y, z.
pub const CHANNELS: usize = 9;
/// Channels in and out of the four convolutions.
pub const CONV_CHANNELS: [usize; 5] = [9, 9, 18, 36, 72];
/// Kernel length of every convolution.
pub const KERNEL: usize = 2;
/// Dropout rate during training (the identity at inference).
pub const DROPOUT: f32 = 0.25;
/// LSTM units.
pub const HIDDEN: usize = 100;
/// Gates of an LSTM (input, forget, cell, output: PyTorch's order, `ifgo`).
pub const GATES: usize = 4;

/// One tensor of the weight file: its name and shape (PyTorch's layout).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TensorSpec {
    /// Name in the weight file, e.g. `conv1.weight`.
    pub name: &'static str,
    /// Shape, row-major.
    pub shape: Vec<usize>,
    /// Whether the tensor is a bias vector (counted as a bias, not a weight).
    pub bias: bool,
}

impl TensorSpec {
    /// Number of values.
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }

    /// Whether the tensor holds no value (never, for the thesis network).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Largest window accepted, timesteps (bounds the memory a model file can ask for).
pub const MAX_WINDOW: usize = 4096;
/// Largest input channel count accepted.
pub const MAX_CHANNELS: usize = 64;
/// Largest output count accepted.
pub const MAX_OUTPUTS: usize = 1024;

/// A CNN-LSTM of the thesis's family.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Architecture {
    /// Timesteps per window (200 in the thesis).
    pub window: usize,
    /// Input channels (9 in the thesis: accelerometer, gyroscope, magnetometer).
    pub in_channels: usize,
    /// Steps averaged after the convolutions (1: none, the thesis).
    pub pool: usize,
    /// Outputs of the dense layer (2 in the thesis's configuration).
    pub n_out: usize,
}

/// Names of the convolutions' kernels and biases, in order.
pub(crate) const CONV_NAMES: [(&str, &str); 4] = [
    ("conv1.weight", "conv1.bias"),
    ("conv2.weight", "conv2.bias"),
    ("conv3.weight", "conv3.bias"),
    ("conv4.weight", "conv4.bias"),
];

impl Architecture {
    /// The thesis's configuration with `n_out` outputs.
    pub const fn thesis(n_out: usize) -> Self {
        Architecture { window: WINDOW, in_channels: CHANNELS, pool: 1, n_out }
    }

    /// The family's member with `in_channels` inputs, `pool` steps averaged before the LSTM, over
    /// `window` steps; `None` when the combination is not usable (a zero, a value above its
    /// `MAX_*`, or a window that `pool` does not divide).
    pub fn cnn_lstm(window: usize, in_channels: usize, pool: usize, n_out: usize) -> Option<Self> {
        let ok = (1..=MAX_WINDOW).contains(&window)
            && (1..=MAX_CHANNELS).contains(&in_channels)
            && (1..=window).contains(&pool)
            && window.is_multiple_of(pool)
            && (1..=MAX_OUTPUTS).contains(&n_out);
        ok.then_some(Architecture { window, in_channels, pool, n_out })
    }

    /// Whether [`Self::cnn_lstm`] would build this one: the check for an `Architecture` put
    /// together by hand (its fields are public), before anything is sized from it.
    pub fn is_usable(&self) -> bool {
        Self::cnn_lstm(self.window, self.in_channels, self.pool, self.n_out) == Some(*self)
    }

    /// [`Self::is_usable`] as the error both engines give for an architecture they cannot build.
    pub fn check(&self) -> Result<(), super::error::ModelError> {
        if self.is_usable() {
            Ok(())
        } else {
            Err(super::error::ModelError::Graph(format!("{self:?} is not a usable network (window, channels, pool, outputs)")))
        }
    }

    /// Whether this is the thesis's network (9 channels, 200 steps, no pooling).
    pub fn is_thesis(&self) -> bool {
        self.window == WINDOW && self.in_channels == CHANNELS && self.pool == 1
    }

    /// Channels in and out of the four convolutions: `in_channels`, then the thesis's 9, 18, 36, 72.
    pub fn conv_channels(&self) -> [usize; 5] {
        let mut c = CONV_CHANNELS;
        c[0] = self.in_channels;
        c
    }

    /// Steps the LSTM runs over: `window / pool`.
    pub fn lstm_steps(&self) -> usize {
        self.window / self.pool.max(1)
    }

    /// Every tensor of the weight file, in the file's order: `conv{1..4}.weight [out, in, 2]`,
    /// `conv{1..4}.bias [out]`, `lstm.weight_ih [400, 72]`, `lstm.weight_hh [400, 100]`,
    /// `lstm.bias [400]` (folded), `dense.weight [n_out, 100]`, `dense.bias [n_out]`.
    pub fn tensors(&self) -> Vec<TensorSpec> {
        let mut t = Vec::with_capacity(13);
        let conv = self.conv_channels();
        for (i, (w, b)) in CONV_NAMES.iter().enumerate() {
            let (c_in, c_out) = (conv[i], conv[i + 1]);
            t.push(TensorSpec { name: w, shape: vec![c_out, c_in, KERNEL], bias: false });
            t.push(TensorSpec { name: b, shape: vec![c_out], bias: true });
        }
        let lstm_in = CONV_CHANNELS[4];
        t.push(TensorSpec { name: "lstm.weight_ih", shape: vec![GATES * HIDDEN, lstm_in], bias: false });
        t.push(TensorSpec { name: "lstm.weight_hh", shape: vec![GATES * HIDDEN, HIDDEN], bias: false });
        t.push(TensorSpec { name: "lstm.bias", shape: vec![GATES * HIDDEN], bias: true });
        t.push(TensorSpec { name: "dense.weight", shape: vec![self.n_out, HIDDEN], bias: false });
        t.push(TensorSpec { name: "dense.bias", shape: vec![self.n_out], bias: true });
        t
    }

    /// Parameters, the LSTM's biases folded: 76,503 with 2 outputs.
    pub fn parameter_count(&self) -> usize {
        self.tensors().iter().map(TensorSpec::len).sum()
    }

    /// Weights (kernels and matrices): 75,966 with 2 outputs.
    pub fn weight_count(&self) -> usize {
        self.tensors().iter().filter(|t| !t.bias).map(TensorSpec::len).sum()
    }

    /// Biases, the LSTM's folded: 537 with 2 outputs.
    pub fn bias_count(&self) -> usize {
        self.tensors().iter().filter(|t| t.bias).map(TensorSpec::len).sum()
    }

    /// Parameters as PyTorch counts them (two LSTM bias vectors): 76,903 with 2 outputs.
    pub fn pytorch_parameter_count(&self) -> usize {
        self.parameter_count() + GATES * HIDDEN
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_configuration_has_76503_parameters() {
        let a = Architecture::thesis(2);
        assert_eq!(a.parameter_count(), 76_503);
        assert_eq!(a.weight_count(), 75_966);
        assert_eq!(a.bias_count(), 537);
        assert_eq!(a.pytorch_parameter_count(), 76_903);
    }

    #[test]
    fn generalising_model_counts() {
        // 6 channels: conv1 loses 3 × 9 × 2 = 54 weights; pooling has no parameters.
        let a = Architecture::cnn_lstm(200, 6, 4, 2).unwrap();
        assert_eq!(a.parameter_count(), 76_503 - 54);
        assert_eq!(a.lstm_steps(), 50);
        assert!(!a.is_thesis() && Architecture::thesis(2).is_thesis());
        assert_eq!(Architecture::cnn_lstm(200, 6, 3, 2), None);
        assert_eq!(Architecture::cnn_lstm(0, 6, 1, 2), None);
        assert_eq!(Architecture::cnn_lstm(200, 0, 1, 2), None);
        assert_eq!(Architecture::cnn_lstm(200, 6, 1, 0), None);
    }

    #[test]
    fn shapes_chain() {
        let t = Architecture::thesis(3).tensors();
        assert_eq!(t.len(), 13);
        assert_eq!(t[6].shape, vec![72, 36, 2]);
        assert_eq!(t[11].shape, vec![3, 100]);
    }
}
