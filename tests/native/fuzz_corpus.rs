//! The fuzz targets' committed inputs replayed on stable Rust (issue 13): the hand-made seeds
//! (`fuzz/seeds/<target>/`) and every input a campaign found a crash with
//! (`fuzz/regressions/<target>/`, each kept after its fix). `scripts/fuzz.sh` runs the campaigns.
#![cfg(not(target_arch = "wasm32"))]

#[path = "../common/fuzz_targets.rs"]
mod targets;

fn inputs(target: &str) -> Vec<(String, Vec<u8>)> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut out = Vec::new();
    for dir in ["seeds", "regressions"] {
        let Ok(entries) = std::fs::read_dir(root.join(dir).join(target)) else { continue };
        for e in entries {
            let p = e.unwrap().path();
            if p.is_file() && p.file_name().is_some_and(|n| n != ".gitkeep") {
                out.push((p.display().to_string(), std::fs::read(&p).unwrap()));
            }
        }
    }
    out
}

/// A target's name and body.
type Target = (&'static str, fn(&[u8]));

#[test]
fn every_committed_fuzz_input_replays_without_a_panic() {
    let targets: [Target; 5] = [("readers", targets::readers), ("model", targets::model), ("stream", targets::stream), ("live", targets::live), ("plan", targets::plan)];
    for (name, f) in targets {
        let inputs = inputs(name);
        assert!(!inputs.is_empty(), "no seeds for {name}");
        for (file, bytes) in inputs {
            if std::panic::catch_unwind(|| f(&bytes)).is_err() {
                panic!("{file} panics the {name} target");
            }
        }
    }
}
