//! The thesis network's forward pass, built from a checked [`Weights`], on one of two engines
//! ([`Engine`]): the hand-fused kernel ([`super::kernel`], the default) or a tract-core graph
//! (`tract_graph`, with the `tract` feature, on by default), the reference the kernel is checked
//! against.

use super::arch::Architecture;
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
    /// reference implementation. Only in a build with the `tract` feature (the default, and the
    /// npm package's); without it, asking for it is [`ModelError::EngineUnavailable`].
    Tract,
}

#[derive(Debug, Clone)]
enum Inner {
    Fused(Box<Kernel>),
    #[cfg(feature = "tract")]
    Tract(super::tract_graph::Plan),
}

/// The network, ready to run on one window at a time.
#[derive(Debug, Clone)]
pub struct Network {
    inner: Inner,
    arch: Architecture,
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
            #[cfg(feature = "tract")]
            Engine::Tract => Inner::Tract(super::tract_graph::Plan::new(weights)?),
            #[cfg(not(feature = "tract"))]
            Engine::Tract => return Err(ModelError::EngineUnavailable("tract")),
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
            #[cfg(feature = "tract")]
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
        match (&self.inner, scratch) {
            (Inner::Fused(k), Some(s)) => k.run(s, window, out),
            (Inner::Fused(k), None) => k.run(&mut self.scratch(), window, out),
            #[cfg(feature = "tract")]
            (Inner::Tract(plan), _) => plan.run(window, w, c, out),
        }
    }

    /// [`Self::run_into`], returning the outputs.
    pub fn run(&self, window: &[f32]) -> Result<Vec<f32>, ModelError> {
        let mut out = vec![0.0; self.arch.n_out];
        self.run_into(window, &mut out)?;
        Ok(out)
    }
}
