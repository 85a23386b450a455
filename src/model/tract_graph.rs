//! The network as a tract-core graph (the reference engine, [`super::network::Engine::Tract`];
//! the `tract` feature, on by default): built once from checked weights, optimised, run one
//! window at a time.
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

use std::sync::Arc;

use tract_core::internal::*;
use tract_core::ops::array::Slice;
use tract_core::ops::cnn::{Conv, KernelFormat, PaddingSpec, PoolSpec, SumPool};
use tract_core::ops::einsum::EinSum;
use tract_core::ops::math;
use tract_core::ops::nn::{sigmoid, DataFormat};
use tract_core::ops::scan::{InputMapping, OutputMapping, Scan, ScanInfo};

use super::arch::{HIDDEN, KERNEL};
use super::error::ModelError;
use super::weights::Weights;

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

/// tract's optimised plan of the network.
#[derive(Debug, Clone)]
pub(super) struct Plan(Arc<TypedRunnableModel>);

impl Plan {
    /// Builds and optimises the graph of checked weights.
    pub(super) fn new(weights: &Weights) -> Result<Self, ModelError> {
        super::run_constructors();
        let model = build(weights).map_err(graph_err)?;
        Ok(Plan(SimplePlan::new(model).map_err(graph_err)?))
    }

    /// Runs one checked window (`steps × channels` finite values) into `out`.
    pub(super) fn run(&self, window: &[f32], steps: usize, channels: usize, out: &mut [f32]) -> Result<(), ModelError> {
        let input = Tensor::from_shape(&[1, steps, channels], window).map_err(graph_err)?;
        let result = self.0.run(tvec!(input.into_tvalue())).map_err(graph_err)?;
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
}
