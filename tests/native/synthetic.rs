//! Native known-answer test on the synthetic walk.
#![cfg(not(target_arch = "wasm32"))]
include!("../common/known_answer.rs");

#[test]
fn synthetic_walk_known_answer() {
    let (x, y) = synthetic_known_answer();
    println!("final {x:.3} {y:.3}");
}
