//! Learning, beside the navigation stages: the data set builder (windows of resampled, filtered
//! sensor data with labels from the landmarks' ground truth, [`dataset`]), the committed
//! train/validate/test split ([`split`]), and the thesis's CNN-LSTM network: its architecture
//! ([`arch`]), the weight file and its metadata ([`weights`], [`metadata`]), and the forward
//! pass ([`network`]: the hand-fused [`kernel`] by default, tract-core's graph as the reference,
//! with the `tract` feature); the streaming window ([`stream`]) and a model as a
//! navigation method loads it ([`learned_model`]).

pub mod arch;
// The data-set builder and the split serve training and evaluation, natively only: no wasm
// export uses them.
#[cfg(not(target_arch = "wasm32"))]
pub mod dataset;
pub mod error;
pub mod kernel;
pub mod learned_model;
pub mod metadata;
pub mod network;
mod simd;
#[cfg(not(target_arch = "wasm32"))]
pub mod split;
pub mod stream;
#[cfg(feature = "tract")]
mod tract_graph;
pub mod weights;

/// Runs the module's static constructors once (WebAssembly only; elsewhere the loader does).
/// tract registers its operators and kernels from constructors (`inventory`), so this comes
/// before anything touches tract: the package's `start`, and [`network::Network::new`] for hosts
/// that never call `start` (wasm-bindgen-test). Cheap after the first call.
pub fn run_constructors() {
    #[cfg(target_arch = "wasm32")]
    // SAFETY: `_initialize` runs `__wasm_call_ctors` at most once.
    unsafe {
        _initialize()
    };
}

/// The module's constructors, once. Defining `_initialize` makes the linker build a *reactor*
/// (initialised once by its host) instead of a *command*, which wraps every export in a call to
/// `__wasm_call_ctors`: with tract's registrations that was about 0.9 µs on every call from
/// JavaScript, four fifths of a Madgwick update's time (docs/PERFORMANCE.md).
///
/// # Safety
/// Runs the linker-generated constructors; idempotent.
#[cfg(target_arch = "wasm32")]
#[no_mangle]
pub unsafe extern "C" fn _initialize() {
    static DONE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
    if !DONE.swap(true, std::sync::atomic::Ordering::SeqCst) {
        extern "C" {
            fn __wasm_call_ctors();
        }
        // SAFETY: the linker defines it; the flag above makes this the only call.
        unsafe { __wasm_call_ctors() };
    }
}
