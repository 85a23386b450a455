//! The thesis network's forward pass, built from a checked [`Weights`], on one of two engines
//! ([`Engine`]): the hand-fused kernel ([`super::kernel`], the default) or a tract-core graph,
//! described here (the reference the kernel is checked against).
//!
//! * Convolutions: tract's `Conv` op on `[batch, time, channel]` (NHWC with one spatial axis, so no
//!   transposes), kernel `[out, in, 2]` (OIHW, PyTorch's layout), explicit padding one step before
//!   and none after (causal).
//! * ELU: `max(x, 0) + exp(min(x, 0)) - 1`, from tract's element-wise and binary ops (tract-core
//!   has no ELU op).
//! * LSTM: the input projection `x · W_ihᵀ + b` of all 200 steps in one matrix product, then
//!   tract's `Scan` op over time with a small body (one `h · W_hhᵀ` product, the four gates, the
//!   cell update). A `Scan` rather than 200 unrolled steps: a graph of ~20 body nodes instead of
//!   ~3,000, which tract optimises in milliseconds (an unrolled graph makes loading slow, on wasm
//!   most), and the same op tract-onnx uses for ONNX's LSTM. The state is reset every run.
//! * Dense: `h_last · Wᵀ + b`.
//!
//! Tract's `sigmoid` and `tanh` are rational approximations (about 1e-7 from the exact functions),
//! far inside the 1e-4 parity with onnxruntime.

use tract_core::internal::*;
use tract_core::ops::array::Slice;
use tract_core::ops::cnn::{Conv, KernelFormat, PaddingSpec, PoolSpec, SumPool};
use tract_core::ops::einsum::EinSum;
use tract_core::ops::math;
use tract_core::ops::nn::{sigmoid, DataFormat};
use tract_core::ops::scan::{InputMapping, OutputMapping, Scan, ScanInfo};

use super::arch::{Architecture, HIDDEN, KERNEL};
use super::error::ModelError;
use super::kernel::{Kernel, Scratch};
use super::metadata::Metadata;
use super::weights::Weights;

/// Which implementation runs the forward pass (the same arithmetic; outputs agree to about 1e-6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Engine {
    /// The hand-fused kernel ([`super::kernel`]): register-blocked products into buffers made
    /// once; 2-3× faster than tract in wasm (docs/PERFORMANCE.md). The default.
    #[default]
    Fused,
    /// tract-core's optimised graph of the network (convolutions, `Scan` over the LSTM): the
    /// reference implementation.
    Tract,
}

#[derive(Debug, Clone)]
enum Inner {
    Fused(Box<Kernel>),
    Tract(Arc<TypedRunnableModel>),
}

/// The network, ready to run on one window at a time.
#[derive(Debug, Clone)]
pub struct Network {
    inner: Inner,
    arch: Architecture,
}

fn graph_err(e: impl std::fmt::Display) -> ModelError {
    ModelError::Graph(format!("{e:#}"))
}

/// A constant of `shape` from `values` (checked by [`Weights`] to have that many).
fn constant(m: &mut TypedModel, name: &str, shape: &[usize], values: &[f32]) -> TractResult<OutletId> {
    let t = Tensor::from_shape(shape, values)?;
    m.add_const(name, t)
}

fn scalar3(m: &mut TypedModel, name: &str, v: f32) -> TractResult<OutletId> {
    m.add_const(name, Tensor::from_shape(&[1, 1, 1], &[v])?)
}

/// `ELU(x) = max(x, 0) + exp(min(x, 0)) - 1` on a rank-3 wire.
fn elu(m: &mut TypedModel, name: &str, x: OutletId) -> TractResult<OutletId> {
    let zero = scalar3(m, &format!("{name}.zero"), 0.0)?;
    let one = scalar3(m, &format!("{name}.one"), 1.0)?;
    let pos = m.wire_node(format!("{name}.pos"), math::max(), &[x, zero])?[0];
    let neg = m.wire_node(format!("{name}.neg"), math::min(), &[x, zero])?[0];
    let e = m.wire_node(format!("{name}.exp"), math::exp(), &[neg])?[0];
    let em1 = m.wire_node(format!("{name}.expm1"), math::sub(), &[e, one])?[0];
    Ok(m.wire_node(format!("{name}.out"), math::add(), &[pos, em1])?[0])
}

fn einsum(m: &mut TypedModel, name: &str, expr: &str, a: OutletId, b: OutletId) -> TractResult<OutletId> {
    let op = EinSum::new(expr.parse()?, f32::datum_type());
    Ok(m.wire_node(name, op, &[a, b])?[0])
}

/// The LSTM step: state `h`, `c` `[1, H]`, input projection `xw_t` `[1, 1, 4H]` → `h'`, `c'`.
fn lstm_body(w_hh: &[f32]) -> TractResult<TypedModel> {
    let h4 = 4 * HIDDEN;
    let mut b = TypedModel::default();
    let h = b.add_source("h", f32::fact([1, HIDDEN]))?;
    let c = b.add_source("c", f32::fact([1, HIDDEN]))?;
    let xw = b.add_source("xw", f32::fact([1, 1, h4]))?;
    let xw = b.wire_node("xw.squeeze", AxisOp::Rm(1), &[xw])?[0];
    let w = constant(&mut b, "w_hh", &[h4, HIDDEN], w_hh)?;
    let hw = einsum(&mut b, "hw", "bk,gk->bg", h, w)?;
    let pre = b.wire_node("pre", math::add(), &[xw, hw])?[0];
    let gate = |b: &mut TypedModel, k: usize, name: &str| -> TractResult<OutletId> {
        Ok(b.wire_node(name, Slice::new(1, k * HIDDEN, (k + 1) * HIDDEN), &[pre])?[0])
    };
    let (i, f, g, o) = (gate(&mut b, 0, "i.pre")?, gate(&mut b, 1, "f.pre")?, gate(&mut b, 2, "g.pre")?, gate(&mut b, 3, "o.pre")?);
    let i = b.wire_node("i", sigmoid(), &[i])?[0];
    let f = b.wire_node("f", sigmoid(), &[f])?[0];
    let g = b.wire_node("g", math::tanh(), &[g])?[0];
    let o = b.wire_node("o", sigmoid(), &[o])?[0];
    let fc = b.wire_node("fc", math::mul(), &[f, c])?[0];
    let ig = b.wire_node("ig", math::mul(), &[i, g])?[0];
    let c2 = b.wire_node("c_next", math::add(), &[fc, ig])?[0];
    let tc = b.wire_node("tanh_c", math::tanh(), &[c2])?[0];
    let h2 = b.wire_node("h_next", math::mul(), &[o, tc])?[0];
    b.select_output_outlets(&[h2, c2])?;
    Ok(b)
}

fn build(w: &Weights) -> TractResult<TypedModel> {
    let get = |n: &str| w.get(n).ok_or_else(|| format_err!("tensor {n} missing"));
    let mut m = TypedModel::default();
    let arch = w.arch;
    let conv_channels = arch.conv_channels();
    let mut x = m.add_source("imu", f32::fact([1, arch.window, arch.in_channels]))?;
    for layer in 0..4 {
        let (c_in, c_out) = (conv_channels[layer], conv_channels[layer + 1]);
        let name = format!("conv{}", layer + 1);
        let k = constant(&mut m, &format!("{name}.weight"), &[c_out, c_in, KERNEL], get(&format!("{name}.weight"))?)?;
        let bias = constant(&mut m, &format!("{name}.bias"), &[c_out], get(&format!("{name}.bias"))?)?;
        let conv = Conv {
            pool_spec: PoolSpec {
                data_format: DataFormat::NHWC,
                kernel_shape: tvec!(KERNEL),
                padding: PaddingSpec::Explicit(tvec!(KERNEL - 1), tvec!(0)),
                dilations: None,
                strides: None,
                input_channels: c_in,
                output_channels: c_out,
            },
            kernel_fmt: KernelFormat::OIHW,
            group: 1,
            q_params: None,
        };
        let y = m.wire_node(&name, conv, &[x, k, bias])?[0];
        x = elu(&mut m, &format!("{name}.elu"), y)?;
    }
    if arch.pool > 1 {
        // Average of `pool` consecutive steps (PyTorch's AvgPool1d: kernel = stride = pool).
        let c = conv_channels[4];
        let pool = SumPool {
            pool_spec: PoolSpec {
                data_format: DataFormat::NHWC,
                kernel_shape: tvec!(arch.pool),
                padding: PaddingSpec::Valid,
                dilations: None,
                strides: Some(tvec!(arch.pool)),
                input_channels: c,
                output_channels: c,
            },
            count_include_pad: false,
            normalize: true,
        };
        x = m.wire_node("pool", pool, &[x])?[0];
    }
    // Dropout: the identity at inference.
    let h4 = 4 * HIDDEN;
    let w_ih = constant(&mut m, "lstm.weight_ih", &[h4, conv_channels[4]], get("lstm.weight_ih")?)?;
    let xw = einsum(&mut m, "lstm.xw", "btc,gc->btg", x, w_ih)?;
    let b = constant(&mut m, "lstm.bias", &[1, 1, h4], get("lstm.bias")?)?;
    let xw = m.wire_node("lstm.xw_b", math::add(), &[xw, b])?[0];
    let zeros = vec![0f32; HIDDEN];
    let h0 = constant(&mut m, "lstm.h0", &[1, HIDDEN], &zeros)?;
    let c0 = constant(&mut m, "lstm.c0", &[1, HIDDEN], &zeros)?;
    let body = lstm_body(get("lstm.weight_hh")?)?;
    let mut scan = Scan::new(
        body,
        vec![InputMapping::State, InputMapping::State, InputMapping::Scan(ScanInfo { axis: 1, chunk: 1 })],
        vec![
            OutputMapping { scan: None, full_dim_hint: None, last_value_slot: Some(0), state: true },
            OutputMapping { scan: None, full_dim_hint: None, last_value_slot: None, state: true },
        ],
        0,
    )?;
    scan.reset_every_turn = true;
    let h_last = m.wire_node("lstm", scan, &[h0, c0, xw])?[0];
    let n_out = w.arch.n_out;
    let dw = constant(&mut m, "dense.weight", &[n_out, HIDDEN], get("dense.weight")?)?;
    let y = einsum(&mut m, "dense.mm", "bk,ok->bo", h_last, dw)?;
    let db = constant(&mut m, "dense.bias", &[1, n_out], get("dense.bias")?)?;
    let y = m.wire_node("output", math::add(), &[y, db])?[0];
    m.select_output_outlets(&[y])?;
    m.into_optimized()
}

impl Network {
    /// Builds the network from checked weights on the default engine ([`Engine::Fused`]).
    pub fn new(weights: &Weights) -> Result<Self, ModelError> {
        Self::with_engine(weights, Engine::default())
    }

    /// Builds the network from checked weights on `engine`.
    pub fn with_engine(weights: &Weights, engine: Engine) -> Result<Self, ModelError> {
        // A hand-built `Weights` may name any architecture; one read from a file is checked.
        weights.arch.check()?;
        let inner = match engine {
            Engine::Fused => Inner::Fused(Box::new(Kernel::new(weights)?)),
            Engine::Tract => {
                super::run_constructors();
                let model = build(weights).map_err(graph_err)?;
                Inner::Tract(SimplePlan::new(model).map_err(graph_err)?)
            }
        };
        Ok(Network { inner, arch: weights.arch })
    }

    /// Reads a weight file and, where given, its metadata JSON, checks both and that they agree,
    /// and builds the network on the default engine.
    pub fn load(weights: &[u8], metadata: Option<&str>) -> Result<Self, ModelError> {
        Self::load_with(weights, metadata, Engine::default())
    }

    /// [`Self::load`] on `engine`.
    pub fn load_with(weights: &[u8], metadata: Option<&str>, engine: Engine) -> Result<Self, ModelError> {
        let w = Weights::from_bytes(weights)?;
        if let Some(json) = metadata {
            Metadata::from_json(json)?.check(&w, weights)?;
        }
        Self::with_engine(&w, engine)
    }

    /// The engine that runs it.
    pub fn engine(&self) -> Engine {
        match self.inner {
            Inner::Fused(_) => Engine::Fused,
            Inner::Tract(_) => Engine::Tract,
        }
    }

    /// Working memory for [`Self::run_with`] (the fused engine's buffers; unused by tract's).
    pub fn scratch(&self) -> Scratch {
        Scratch::new(self.arch)
    }

    /// Outputs of the dense layer.
    pub fn n_out(&self) -> usize {
        self.arch.n_out
    }

    /// The architecture it was built for.
    pub fn architecture(&self) -> &Architecture {
        &self.arch
    }

    /// Runs the network on one window: `window × in_channels` values, time-major
    /// (`window[t * in_channels + c]`), already median-filtered and standardised. Writes `n_out`
    /// values into `out`. Allocates its working memory per call: a runner of many windows keeps a
    /// [`Self::scratch`] and calls [`Self::run_with`].
    pub fn run_into(&self, window: &[f32], out: &mut [f32]) -> Result<(), ModelError> {
        self.run_checked(None, window, out)
    }

    /// [`Self::run_into`] with working memory from [`Self::scratch`]: no allocation on the
    /// fused engine.
    pub fn run_with(&self, scratch: &mut Scratch, window: &[f32], out: &mut [f32]) -> Result<(), ModelError> {
        self.run_checked(Some(scratch), window, out)
    }

    /// The checks, then the engine; the fused one makes a scratch when none is given.
    fn run_checked(&self, scratch: Option<&mut Scratch>, window: &[f32], out: &mut [f32]) -> Result<(), ModelError> {
        let (w, c) = (self.arch.window, self.arch.in_channels);
        if window.len() != w * c {
            return Err(ModelError::Input(format!("{} values, expected {w} × {c}", window.len())));
        }
        if out.len() != self.arch.n_out {
            return Err(ModelError::Input(format!("output of {} values, the network has {}", out.len(), self.arch.n_out)));
        }
        if let Some(i) = window.iter().position(|v| !v.is_finite()) {
            return Err(ModelError::Input(format!("value {i} (step {}, channel {}) is not finite", i / c, i % c)));
        }
        let plan = match (&self.inner, scratch) {
            (Inner::Fused(k), Some(s)) => return k.run(s, window, out),
            (Inner::Fused(k), None) => return k.run(&mut self.scratch(), window, out),
            (Inner::Tract(plan), _) => plan,
        };
        let input = Tensor::from_shape(&[1, w, c], window).map_err(graph_err)?;
        let result = plan.run(tvec!(input.into_tvalue())).map_err(graph_err)?;
        let y = result.first().ok_or_else(|| ModelError::Graph("no output".into()))?;
        let y = y.to_plain_array_view::<f32>().map_err(graph_err)?;
        if y.len() != out.len() {
            return Err(ModelError::Graph(format!("output of {} values, expected {}", y.len(), out.len())));
        }
        for (o, v) in out.iter_mut().zip(y.iter()) {
            *o = *v;
        }
        Ok(())
    }

    /// [`Self::run_into`], returning the outputs.
    pub fn run(&self, window: &[f32]) -> Result<Vec<f32>, ModelError> {
        let mut out = vec![0.0; self.arch.n_out];
        self.run_into(window, &mut out)?;
        Ok(out)
    }
}
