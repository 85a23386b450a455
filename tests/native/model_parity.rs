//! The thesis network on both engines (native) against onnxruntime on the ONNX file it was converted
//! from (fixture by `scripts/model_fixture.py`), and its load-time errors. The same checks run in
//! wasm (`wasm.rs`).
#![cfg(not(target_arch = "wasm32"))]

include!("../common/model_parity.rs");

#[test]
fn both_engines_equal_onnxruntime_to_1e_4() {
    let worst = model_parity();
    println!("largest |engine - onnxruntime|: {worst:e}");
}

#[test]
fn bad_model_files_are_errors_at_load_time() {
    model_bad_inputs();
}

#[test]
fn shipped_models_load_and_refuse_mismatched_metadata() {
    shipped_models_load();
}
