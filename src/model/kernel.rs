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
use super::simd::{self, Lanes, V4};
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
/// of 4), `b` row-major `[k, n]`, `out` rows `ldo` apart. Blocks of 4 rows × `W` vectors `L` keep
/// `4 · W` accumulators in registers (8: four lanes × 2, 4 × 8 columns; eight lanes × 2, 4 × 16),
/// with 4 × 8, 4 × 4, 1 × … at the edges. Inlined on x86-64, so that the AVX path compiles it
/// with AVX.
#[cfg_attr(target_arch = "x86_64", inline(always))]
#[allow(clippy::too_many_arguments)]
fn gemm<L: Lanes, const W: usize>(a: &[f32], lda: usize, rows: usize, k: usize, b: &[f32], n: usize, bias: &[f32], out: &mut [f32], ldo: usize, elu: bool) {
    let mut m = 0;
    while m + 4 <= rows {
        row_block::<L, 4, W>(a, lda, m, k, b, n, bias, out, ldo, elu);
        m += 4;
    }
    while m < rows {
        row_block::<L, 1, W>(a, lda, m, k, b, n, bias, out, ldo, elu);
        m += 1;
    }
}

/// Rows `m .. m + R` of [`gemm`]: `W` vectors `L` of columns at a time, then 8 and a last 4 on
/// four lanes.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn row_block<L: Lanes, const R: usize, const W: usize>(a: &[f32], lda: usize, m: usize, k: usize, b: &[f32], n: usize, bias: &[f32], out: &mut [f32], ldo: usize, elu: bool) {
    let mut j = 0;
    while j + L::N * W <= n {
        block::<L, R, W>(a, lda, m, k, b, n, j, bias, out, ldo, elu);
        j += L::N * W;
    }
    while j + 8 <= n {
        block::<V4, R, 2>(a, lda, m, k, b, n, j, bias, out, ldo, elu);
        j += 8;
    }
    if j < n {
        block::<V4, R, 1>(a, lda, m, k, b, n, j, bias, out, ldo, elu);
    }
}

/// Rows `m .. m + R`, the `L::N · NV` columns from `j`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn block<L: Lanes, const R: usize, const NV: usize>(a: &[f32], lda: usize, m: usize, k: usize, b: &[f32], n: usize, j: usize, bias: &[f32], out: &mut [f32], ldo: usize, elu: bool) {
    let rows: [&[f32]; R] = std::array::from_fn(|r| &a[(m + r) * lda..(m + r) * lda + k]);
    let mut acc = [[L::splat(0.0); NV]; R];
    for (kk, brow) in b.chunks_exact(n).take(k).enumerate() {
        let bv: [L; NV] = std::array::from_fn(|v| L::load(&brow[j + L::N * v..]));
        for r in 0..R {
            let x = L::splat(rows[r][kk]);
            for v in 0..NV {
                acc[r][v] = acc[r][v].mul_add(x, bv[v]);
            }
        }
    }
    for (r, acc) in acc.iter().enumerate() {
        let o = &mut out[(m + r) * ldo + j..];
        for (v, a) in acc.iter().enumerate() {
            let y = a.add(L::load(&bias[j + L::N * v..]));
            let y = if elu { y.elu() } else { y };
            y.store(&mut o[L::N * v..]);
        }
    }
}

/// `acc[j] += Σ_k h[k] · w[k, j]` for the `L::N · NV` columns from `j`, `w` row-major
/// `[h.len(), n]`.
#[inline(always)]
fn matvec_block<L: Lanes, const NV: usize>(h: &[f32], w: &[f32], n: usize, j: usize, acc: &mut [f32]) {
    let mut s: [L; NV] = std::array::from_fn(|v| L::load(&acc[j + L::N * v..]));
    for (hk, wrow) in h.iter().zip(w.chunks_exact(n)) {
        let x = L::splat(*hk);
        let wrow = &wrow[j..j + L::N * NV];
        for v in 0..NV {
            s[v] = s[v].mul_add(x, L::load(&wrow[L::N * v..]));
        }
    }
    for (v, s) in s.iter().enumerate() {
        s.store(&mut acc[j + L::N * v..]);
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
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX.
            unsafe { self.run_avx(scratch, window, out) };
            return Ok(());
        }
        self.run_with::<V4, 2, 8>(scratch, window, out);
        Ok(())
    }

    /// [`Self::run_with`] on eight lanes, compiled with AVX: the same bits as on four (each lane
    /// computes alike, no fused multiply-add), in about two thirds of the time (docs/PERFORMANCE.md).
    ///
    /// # Safety
    /// The CPU must have AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn run_avx(&self, scratch: &mut Scratch, window: &[f32], out: &mut [f32]) {
        self.run_with::<simd::V8, 2, 8>(scratch, window, out);
    }

    /// The forward pass, its products on `L` (`WG` of them per block of a matrix product, `WM`
    /// per block of the LSTM's matrix-vector product: as many accumulators as the registers
    /// hold, enough to hide the adds' latency), the activations on four lanes; `scratch`,
    /// `window` and `out` checked by [`Self::run`].
    #[inline(always)]
    fn run_with<L: Lanes, const WG: usize, const WM: usize>(&self, scratch: &mut Scratch, window: &[f32], out: &mut [f32]) {
        let arch = self.arch;
        let steps = arch.window;
        let Scratch { layers, pooled, xw, h, c, gates, .. } = scratch;
        // Row 0 of every layer buffer stays zero: the causal padding.
        layers[0][arch.in_channels..].copy_from_slice(window);
        for (l, conv) in self.conv.iter().enumerate() {
            // Five buffers for four layers: `l + 1` is always there.
            let (input, rest) = layers[l..].split_at_mut(1);
            let output = &mut rest[0][conv.stride_out..];
            gemm::<L, WG>(&input[0], conv.stride_in, steps, 2 * conv.stride_in, &conv.kernel, conv.stride_out, &conv.bias, output, conv.stride_out, true);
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
        gemm::<L, WG>(pooled, ch, lstm_steps, ch, &self.w_ih, g, &self.b, xw, g, false);
        h.fill(0.0);
        c.fill(0.0);
        for x in xw.chunks_exact(g) {
            gates.copy_from_slice(x);
            let mut j = 0;
            while j + L::N * WM <= g {
                matvec_block::<L, WM>(h, &self.w_hh, g, j, gates);
                j += L::N * WM;
            }
            while j + 16 <= g {
                matvec_block::<V4, 4>(h, &self.w_hh, g, j, gates);
                j += 16;
            }
            while j < g {
                matvec_block::<V4, 1>(h, &self.w_hh, g, j, gates);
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
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX path gives the four-lane path's bits, on windows of every size of value.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx_path_gives_the_same_bits_as_four_lanes() {
        if !std::arch::is_x86_feature_detected!("avx") {
            eprintln!("no AVX on this CPU: nothing to compare");
            return;
        }
        let w = Weights::from_bytes(include_bytes!("../../models/dl-velocity.safetensors")).unwrap();
        let k = Kernel::new(&w).unwrap();
        let arch = *k.architecture();
        let (mut s1, mut s2) = (k.scratch(), k.scratch());
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
        };
        for scale in [1e-3, 1.0, 3.0, 30.0] {
            let window: Vec<f32> = (0..arch.window * arch.in_channels).map(|_| scale * next()).collect();
            let (mut avx, mut four) = (vec![0.0; arch.n_out], vec![0.0; arch.n_out]);
            k.run(&mut s1, &window, &mut avx).unwrap();
            k.run_with::<V4, 2, 8>(&mut s2, &window, &mut four);
            assert!(avx.iter().all(|v| v.is_finite()), "{avx:?}");
            assert_eq!(avx.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), four.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), "scale {scale}");
        }
    }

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
