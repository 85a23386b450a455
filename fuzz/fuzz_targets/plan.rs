#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "../../tests/common/fuzz_targets.rs"]
mod targets;

fuzz_target!(|data: &[u8]| targets::plan(data));
