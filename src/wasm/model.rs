//! The thesis network for JavaScript: load a weight file (and its metadata JSON), run it on a
//! window. Thin glue over [`crate::model::network::Network`]; errors are its [`ModelError`]
//! messages.
//!
//! [`ModelError`]: crate::model::error::ModelError

use crate::model::network::{Engine, Network};
use wasm_bindgen::prelude::*;

/// A loaded network (`new Model(weightsBytes, metadataJson)`).
#[wasm_bindgen]
pub struct Model {
    net: Network,
}

#[wasm_bindgen]
impl Model {
    /// Reads and checks a weight file and, where given, its metadata JSON; throws on a truncated,
    /// corrupted or mismatched model. `engine`: `"fused"` (the default: the hand-fused kernel) or
    /// `"tract"` (tract-core's graph, the reference); anything else throws.
    #[wasm_bindgen(constructor)]
    pub fn new(weights: &[u8], metadata: Option<String>, engine: Option<String>) -> Result<Model, JsError> {
        let engine = match engine.as_deref() {
            None | Some("fused") => Engine::Fused,
            Some("tract") => Engine::Tract,
            Some(other) => return Err(JsError::new(&format!("engine {other:?}: expected \"fused\" or \"tract\""))),
        };
        let net = Network::load_with(weights, metadata.as_deref(), engine).map_err(|e| JsError::new(&e.to_string()))?;
        Ok(Model { net })
    }

    /// The engine: `"fused"` or `"tract"`.
    #[wasm_bindgen(getter)]
    pub fn engine(&self) -> String {
        match self.net.engine() {
            Engine::Fused => "fused".into(),
            Engine::Tract => "tract".into(),
        }
    }

    /// Outputs of the network.
    #[wasm_bindgen(getter, js_name = nOut)]
    pub fn n_out(&self) -> usize {
        self.net.n_out()
    }

    /// Runs the network on one window (200 × 9 values, time-major, preprocessed).
    pub fn run(&self, window: &[f32]) -> Result<Vec<f32>, JsError> {
        self.net.run(window).map_err(|e| JsError::new(&e.to_string()))
    }
}
