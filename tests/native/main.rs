//! The native integration tests, one module per file, in one test binary: each integration test
//! binary links the whole library (tract included), and sixteen of them took most of `npm test`'s
//! native step. Run one file's tests with `cargo test --release --test native <module>::`, e.g.
//! `cargo test --release --test native model_parity:: -- --nocapture`.
#![cfg(not(target_arch = "wasm32"))]

#[path = "../common/shared.rs"]
mod shared;

mod ahrs_agreement;
mod attitude_props;
mod calibration_real;
mod cli;
mod cli_attitude;
mod consistency;
mod dataset_real;
mod floors_real;
mod foot_real;
mod foot_truth_real;
mod fuzz_corpus;
mod headline;
mod layers;
mod map_real;
mod model_parity;
mod msindoor_real;
mod real_data;
mod robustness_props;
mod steps_real;
mod stride_real;
mod synthetic;
