//! WebAssembly glue (compiled for `wasm32` only), split by exported type. It only converts
//! types between JavaScript and the core: browser events go through [`crate::w3c`], samples
//! through [`crate::pipeline`], and no navigation logic lives here.
//!
//! * [`Navigator`] (`navigator.rs`): live navigation from sensor samples and W3C events;
//! * [`Replay`], [`replay_synthetic`], [`replay_log`] (`replay.rs`): whole logs;
//! * `renderer.rs`: trajectory drawing on a `<canvas>` through web-sys.

mod navigator;
mod renderer;
mod replay;

pub use navigator::Navigator;
pub use replay::{replay_log, replay_synthetic, Replay};

use wasm_bindgen::JsValue;

/// Serialises to a plain JS object (maps as objects, not `Map`s).
fn to_js<T: serde::Serialize>(v: &T) -> JsValue {
    v.serialize(&serde_wasm_bindgen::Serializer::json_compatible()).unwrap_or(JsValue::NULL)
}
