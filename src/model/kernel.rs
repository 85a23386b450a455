//! The network's forward pass by hand: the same arithmetic as the tract graph ([`super::network`]),
//! in a few register-blocked loops over four-lane vectors (`src/model/simd.rs`), into buffers
//! allocated once ([`Scratch`]).
//!
//! Why: tract's generic path ran one window in 2.4 ms in wasm, 2.7 times onnxruntime-web's time,
//! most of it outside the arithmetic (the LSTM's `Scan` runs a small graph per step, with a
//! tensor allocated per node). Here every stage is a matrix product with its activation fused:
//!
//! * **Convolutions** (kernel 2, causal): with a zero step stored before the first, output step `t`
//!   reads input steps `t - 1` and `t`, which are contiguous in the time-major buffer: row `t` of
//!   an `[window, 2 · channels]` matrix whose rows overlap, so no copy (im2col) is needed. The
//!   kernel is packed `[2 · channels_in, channels_out]` (tap 0 on `t - 1`, tap 1 on `t`). Channel
//!   counts are padded to a multiple of four with zero weights (9 → 12, 18 → 20): the padded
//!   outputs stay exactly 0 through ELU.
//! * **Pooling**: the mean of `pool` steps, before the LSTM.
//! * **LSTM**: the input projection of every step in one product, then per step one
//!   matrix-vector product with `W_hh` packed `[hidden, 4 · hidden]`, the gates (PyTorch's `ifgo`)
//!   and the state update.
//! * **Dense**: from the last hidden state.
//!
//! The results equal tract's to about 1e-6 (`tests/common/model_parity.rs` holds both to the
//! onnxruntime fixture).

use super::arch::{Architecture, CONV_NAMES, GATES, HIDDEN, KERNEL};
use super::error::ModelError;
use super::simd::{self, V4};
use super::weights::Weights;

/// Rounds up to a multiple of four lanes.
const fn lanes4(n: usize) -> usize {
    n.div_ceil(4) * 4
}

/// One convolution, packed.
#[derive(Debug, Clone)]
struct Conv {
    /// Input channels as stored (the previous layer's padded count; the window's own count for
    /// the first layer, which is not padded).
    stride_in: usize,
    /// Output channels, padded to a multiple of four.
    stride_out: usize,
    /// `[2 · stride_in, stride_out]`, row-major.
    kernel: Vec<f32>,
    /// `[stride_out]`.
    bias: Vec<f32>,
}

impl Conv {
    fn pack(weight: &[f32], bias: &[f32], c_in: usize, c_out: usize, stride_in: usize) -> Self {
        let stride_out = lanes4(c_out);
        let mut kernel = vec![0.0; KERNEL * stride_in * stride_out];
        for o in 0..c_out {
            for i in 0..c_in {
                for tap in 0..KERNEL {
                    // PyTorch's `[out, in, tap]`; tap 0 multiplies the earlier step.
                    kernel[(tap * stride_in + i) * stride_out + o] = weight[(o * c_in + i) * KERNEL + tap];
                }
            }
        }
        let mut b = vec![0.0; stride_out];
        b[..c_out].copy_from_slice(bias);
        Conv { stride_in, stride_out, kernel, bias: b }
    }
}

/// The network's weights packed for [`Kernel::run`].
#[derive(Debug, Clone)]
pub struct Kernel {
    arch: Architecture,
    conv: [Conv; 4],
    /// `[72, 4 · hidden]`.
    w_ih: Vec<f32>,
    /// `[hidden, 4 · hidden]`.
    w_hh: Vec<f32>,
    /// `[4 · hidden]`, PyTorch's two biases folded.
    b: Vec<f32>,
    /// `[n_out, hidden]`.
    dense_w: Vec<f32>,
    dense_b: Vec<f32>,
}

/// Working memory for [`Kernel::run`], allocated once per runner (no allocation per window).
#[derive(Debug, Clone)]
pub struct Scratch {
    /// Each layer's input and the last one's output, time-major with one zero step first:
    /// `[(window + 1) · stride]`.
    layers: [Vec<f32>; 5],
    /// `[lstm_steps, 72]`.
    pooled: Vec<f32>,
    /// `[lstm_steps, 4 · hidden]`.
    xw: Vec<f32>,
    h: [f32; HIDDEN],
    c: [f32; HIDDEN],
    gates: [f32; GATES * HIDDEN],
    arch: Architecture,
}

impl Scratch {
    /// Working memory for a network of `arch` (about 120 kB for the shipped model). An `arch`
    /// outside [`Architecture::cnn_lstm`]'s limits gets an empty scratch, which [`Kernel::run`]
    /// refuses (no network has that architecture).
    pub fn new(arch: Architecture) -> Self {
        let arch = if arch.is_usable() { arch } else { Architecture { window: 0, in_channels: 0, pool: 1, n_out: 0 } };
        let rows = arch.window + 1;
        let ch = arch.conv_channels();
        let strides = [ch[0], lanes4(ch[1]), lanes4(ch[2]), lanes4(ch[3]), lanes4(ch[4])];
        Scratch {
            layers: strides.map(|s| vec![0.0; rows * s]),
            pooled: vec![0.0; arch.lstm_steps() * strides[4]],
            xw: vec![0.0; arch.lstm_steps() * GATES * HIDDEN],
            h: [0.0; HIDDEN],
            c: [0.0; HIDDEN],
            gates: [0.0; GATES * HIDDEN],
            arch,
        }
    }
}

/// `out[m, j] = act(bias[j] + Σ_k a[m · lda + k] · b[k, j])` for `m < rows`, `j < n` (a multiple
/// of 4), `b` row-major `[k, n]`, `out` rows `ldo` apart. Blocks of 4 rows × 8 columns keep 8
/// accumulators in registers (and 4 × 4, 1 × 8, 1 × 4 at the edges).
#[allow(clippy::too_many_arguments)]
fn gemm(a: &[f32], lda: usize, rows: usize, k: usize, b: &[f32], n: usize, bias: &[f32], out: &mut [f32], ldo: usize, elu: bool) {
    let mut m = 0;
    while m + 4 <= rows {
        row_block::<4>(a, lda, m, k, b, n, bias, out, ldo, elu);
        m += 4;
    }
    while m < rows {
        row_block::<1>(a, lda, m, k, b, n, bias, out, ldo, elu);
        m += 1;
    }
}

/// Rows `m .. m + R` of [`gemm`]: 8 columns at a time, then a last 4.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn row_block<const R: usize>(a: &[f32], lda: usize, m: usize, k: usize, b: &[f32], n: usize, bias: &[f32], out: &mut [f32], ldo: usize, elu: bool) {
    let mut j = 0;
    while j + 8 <= n {
        block::<R, 2>(a, lda, m, k, b, n, j, bias, out, ldo, elu);
        j += 8;
    }
    if j < n {
        block::<R, 1>(a, lda, m, k, b, n, j, bias, out, ldo, elu);
    }
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn block<const R: usize, const NV: usize>(a: &[f32], lda: usize, m: usize, k: usize, b: &[f32], n: usize, j: usize, bias: &[f32], out: &mut [f32], ldo: usize, elu: bool) {
    let rows: [&[f32]; R] = std::array::from_fn(|r| &a[(m + r) * lda..(m + r) * lda + k]);
    let mut acc = [[V4::splat(0.0); NV]; R];
    for (kk, brow) in b.chunks_exact(n).take(k).enumerate() {
        let bv: [V4; NV] = std::array::from_fn(|v| V4::load(&brow[j + 4 * v..]));
        for r in 0..R {
            let x = V4::splat(rows[r][kk]);
            for v in 0..NV {
                acc[r][v] = acc[r][v].mul_add(x, bv[v]);
            }
        }
    }
    for (r, acc) in acc.iter().enumerate() {
        let o = &mut out[(m + r) * ldo + j..];
        for (v, a) in acc.iter().enumerate() {
            let y = a.add(V4::load(&bias[j + 4 * v..]));
            let y = if elu { simd::elu(y) } else { y };
            y.store(&mut o[4 * v..]);
        }
    }
}

/// `acc[j] += Σ_k h[k] · w[k, j]` for the `4 · NV` columns from `j`, `w` row-major `[h.len(), n]`.
#[inline(always)]
fn matvec_block<const NV: usize>(h: &[f32], w: &[f32], n: usize, j: usize, acc: &mut [f32]) {
    let mut s: [V4; NV] = std::array::from_fn(|v| V4::load(&acc[j + 4 * v..]));
    for (hk, wrow) in h.iter().zip(w.chunks_exact(n)) {
        let x = V4::splat(*hk);
        let wrow = &wrow[j..j + 4 * NV];
        for v in 0..NV {
            s[v] = s[v].mul_add(x, V4::load(&wrow[4 * v..]));
        }
    }
    for (v, s) in s.iter().enumerate() {
        s.store(&mut acc[j + 4 * v..]);
    }
}

impl Kernel {
    /// Packs weights (each tensor's length is checked against the architecture: a hand-built
    /// [`Weights`] that does not match is an error, not a panic).
    pub fn new(w: &Weights) -> Result<Self, ModelError> {
        let arch = w.arch;
        arch.check()?;
        // `Weights` from `Weights::from_bytes` are checked; one built by hand may not be: every
        // tensor must be there with its architecture's length, or packing would index past it.
        for spec in arch.tensors() {
            let v = w.get(spec.name).ok_or(ModelError::MissingTensor(spec.name))?;
            if v.len() != spec.len() {
                return Err(ModelError::Shape { name: spec.name, expected: spec.shape.clone(), found: vec![v.len()] });
            }
        }
        let get = |n: &'static str| w.get(n).ok_or(ModelError::MissingTensor(n));
        let ch = arch.conv_channels();
        let mut stride_in = ch[0];
        let mut convs = Vec::with_capacity(4);
        for (l, (wn, bn)) in CONV_NAMES.iter().enumerate() {
            let c = Conv::pack(get(wn)?, get(bn)?, ch[l], ch[l + 1], stride_in);
            stride_in = c.stride_out;
            convs.push(c);
        }
        let conv: [Conv; 4] = convs.try_into().map_err(|_| ModelError::Graph("four convolutions".into()))?;
        let lstm_in = ch[4];
        if conv[3].stride_out != lstm_in {
            return Err(ModelError::Graph(format!("the LSTM's input, {lstm_in} channels, is not a multiple of 4")));
        }
        let g = GATES * HIDDEN;
        let transpose = |m: &[f32], rows: usize, cols: usize| -> Vec<f32> {
            let mut t = vec![0.0; rows * cols];
            for r in 0..rows {
                for c in 0..cols {
                    t[c * rows + r] = m[r * cols + c];
                }
            }
            t
        };
        Ok(Kernel {
            arch,
            conv,
            w_ih: transpose(get("lstm.weight_ih")?, g, lstm_in),
            w_hh: transpose(get("lstm.weight_hh")?, g, HIDDEN),
            b: get("lstm.bias")?.to_vec(),
            dense_w: get("dense.weight")?.to_vec(),
            dense_b: get("dense.bias")?.to_vec(),
        })
    }

    /// The architecture.
    pub fn architecture(&self) -> &Architecture {
        &self.arch
    }

    /// Working memory for this network.
    pub fn scratch(&self) -> Scratch {
        Scratch::new(self.arch)
    }

    /// Runs one window (`window × in_channels`, time-major, finite: the caller checks) into
    /// `out` (`n_out` values), with `scratch` from [`Self::scratch`].
    pub fn run(&self, scratch: &mut Scratch, window: &[f32], out: &mut [f32]) -> Result<(), ModelError> {
        let arch = self.arch;
        if scratch.arch != arch {
            return Err(ModelError::Input("scratch made for another network".into()));
        }
        if window.len() != arch.window * arch.in_channels || out.len() != arch.n_out {
            return Err(ModelError::Input(format!("{} inputs and {} outputs, expected {} and {}", window.len(), out.len(), arch.window * arch.in_channels, arch.n_out)));
        }
        let steps = arch.window;
        let Scratch { layers, pooled, xw, h, c, gates, .. } = scratch;
        // Row 0 of every layer buffer stays zero: the causal padding.
        layers[0][arch.in_channels..].copy_from_slice(window);
        for (l, conv) in self.conv.iter().enumerate() {
            let (input, rest) = layers[l..].split_first_mut().ok_or_else(|| ModelError::Graph("layer buffers".into()))?;
            let output = &mut rest[0][conv.stride_out..];
            gemm(input, conv.stride_in, steps, 2 * conv.stride_in, &conv.kernel, conv.stride_out, &conv.bias, output, conv.stride_out, true);
        }
        let ch = self.conv[3].stride_out;
        let last = &layers[4][ch..];
        let pool = arch.pool;
        let scale = V4::splat(1.0 / pool as f32);
        for (p, dst) in pooled.chunks_exact_mut(ch).enumerate() {
            for j in (0..ch).step_by(4) {
                let mut s = V4::splat(0.0);
                for t in p * pool..(p + 1) * pool {
                    s = s.add(V4::load(&last[t * ch + j..]));
                }
                // 1 / pool is exact for the powers of two used; pool 1 multiplies by 1.
                let s = if pool == 1 { s } else { s.mul(scale) };
                s.store(&mut dst[j..]);
            }
        }
        let g = GATES * HIDDEN;
        let lstm_steps = arch.lstm_steps();
        gemm(pooled, ch, lstm_steps, ch, &self.w_ih, g, &self.b, xw, g, false);
        h.fill(0.0);
        c.fill(0.0);
        for x in xw.chunks_exact(g) {
            gates.copy_from_slice(x);
            let mut j = 0;
            while j + 32 <= g {
                matvec_block::<8>(h, &self.w_hh, g, j, gates);
                j += 32;
            }
            if j + 16 <= g {
                matvec_block::<4>(h, &self.w_hh, g, j, gates);
                j += 16;
            }
            while j < g {
                matvec_block::<1>(h, &self.w_hh, g, j, gates);
                j += 4;
            }
            for u in (0..HIDDEN).step_by(4) {
                let i = simd::sigmoid(V4::load(&gates[u..]));
                let f = simd::sigmoid(V4::load(&gates[HIDDEN + u..]));
                let gg = simd::tanh(V4::load(&gates[2 * HIDDEN + u..]));
                let o = simd::sigmoid(V4::load(&gates[3 * HIDDEN + u..]));
                let c2 = f.mul(V4::load(&c[u..])).add(i.mul(gg));
                c2.store(&mut c[u..]);
                o.mul(simd::tanh(c2)).store(&mut h[u..]);
            }
        }
        for (o, (wrow, b)) in out.iter_mut().zip(self.dense_w.chunks_exact(HIDDEN).zip(&self.dense_b)) {
            *o = b + wrow.iter().zip(h.iter()).map(|(w, x)| w * x).sum::<f32>();
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Weights put together by hand with a short or missing tensor: an error, never a panic.
    #[test]
    fn mismatched_hand_built_weights_are_refused() {
        let w = Weights::from_bytes(include_bytes!("../../models/dl-velocity.safetensors")).unwrap();
        assert!(Kernel::new(&w).is_ok());
        let mut short = w.clone();
        short.tensors[6].1.pop();
        assert!(matches!(Kernel::new(&short), Err(ModelError::Shape { .. })));
        let tract = super::super::network::Engine::Tract;
        assert!(super::super::network::Network::with_engine(&short, tract).is_err(), "tract's graph refuses it too");
        let mut missing = w.clone();
        missing.tensors.remove(9);
        assert!(matches!(Kernel::new(&missing), Err(ModelError::MissingTensor(_))));
        // An architecture outside the limits: refused, and its scratch is empty.
        let mut huge = w.clone();
        huge.arch.window = usize::MAX;
        assert!(Kernel::new(&huge).is_err());
        assert!(super::super::network::Network::with_engine(&huge, tract).is_err());
        assert_eq!(Scratch::new(huge.arch).layers[0].len(), 0);
        // Another output count in the architecture than the dense layer has.
        let mut other = w;
        other.arch.n_out = 5;
        assert!(Kernel::new(&other).is_err());
        assert!(super::super::network::Network::new(&other).is_err());
    }
}
