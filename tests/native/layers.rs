//! The layering of the library, checked: a module imports only from the layers below it (the
//! pipeline's order: samples → signal → attitude → stages → navigation → evaluation → clients),
//! and the command line's modules import each other without cycles. Reads every `crate::`
//! path in the code (comments and `#[cfg(test)]` modules excluded: tests may drive a stage
//! through a whole method).
#![cfg(not(target_arch = "wasm32"))]
use std::collections::BTreeMap;
use std::path::Path;

/// Layer of each top-level module, lowest first. A module may use modules of lower layers only.
const LAYERS: &[(&str, u32)] = &[
    ("sample", 0),
    ("settings", 0),
    ("geo", 1),
    ("hygiene", 1),
    ("w3c", 1),
    ("io", 2),
    ("signal", 2),
    ("calibration", 3),
    ("attitude", 3),
    ("heading", 4),
    ("steps", 4),
    ("stride", 4),
    ("position", 4),
    ("foot", 4),
    ("synthetic", 5),
    ("model", 5),
    ("nav", 6),
    ("eval", 7),
    ("live", 7),
    ("svg", 8),
    ("view", 1),
    ("wasm", 9),
];

/// The code of a source file without comments and without its test modules.
fn code(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let mut out = String::new();
    for line in text.lines() {
        let t = line.trim_start();
        if t.starts_with("#[cfg(test)]") {
            break; // test modules close every file here
        }
        if t.starts_with("//") {
            continue;
        }
        out.push_str(line.split(" // ").next().unwrap_or(""));
        out.push('\n');
    }
    out
}

/// Every `crate::name` in `code`.
fn crate_refs(code: &str) -> Vec<String> {
    let mut refs = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find("crate::") {
        let tail = &rest[i + 7..];
        let name: String = tail.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
        let braced = tail.starts_with('{');
        if braced {
            // `use crate::{a, b::c}`: every first segment inside the braces.
            let inner = &tail[1..tail.find('}').unwrap_or(tail.len())];
            refs.extend(inner.split(',').map(|p| p.trim().split("::").next().unwrap_or("").to_string()).filter(|s| !s.is_empty()));
        } else if !name.is_empty() {
            refs.push(name);
        }
        rest = &rest[i + 7..];
    }
    refs
}

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The references of `module` (layer `own`) that are not to a lower layer.
fn against_layers(module: &str, own: u32, refs: &[String], layer: &BTreeMap<&str, u32>) -> Vec<String> {
    refs.iter()
        .filter(|r| r.as_str() != module)
        .filter_map(|r| match layer.get(r.as_str()) {
            Some(&l) if l < own => None,
            Some(&l) => Some(format!("{module} (layer {own}) uses crate::{r} (layer {l})")),
            None => Some(format!("crate::{r} has no layer")),
        })
        .collect()
}

#[test]
fn no_module_imports_from_a_layer_above_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let layer: BTreeMap<&str, u32> = LAYERS.iter().copied().collect();
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut violations = Vec::new();
    let mut checked = 0;
    for f in files {
        let rel = f.strip_prefix(&src).unwrap();
        let first = rel.components().next().unwrap().as_os_str().to_string_lossy().to_string();
        if first == "bin" || first == "lib.rs" {
            continue;
        }
        let module = first.trim_end_matches(".rs").to_string();
        let own = *layer.get(module.as_str()).unwrap_or_else(|| panic!("{module} (src/{}) has no layer in LAYERS", rel.display()));
        let refs = crate_refs(&code(&f));
        checked += refs.len();
        violations.extend(against_layers(&module, own, &refs, &layer).into_iter().map(|v| format!("src/{}: {v}", rel.display())));
    }
    assert!(checked > 80, "only {checked} crate:: paths found: is the parser broken?");
    assert!(violations.is_empty(), "imports against the layers:\n{}", violations.join("\n"));
}

#[test]
fn the_checker_sees_a_violation() {
    // The parser must find paths in `use` lists, braces and expressions, and skip comments/tests.
    let refs = crate_refs("use crate::{nav::Replay, eval};\nlet x = crate::svg::f();\n");
    assert_eq!(refs, ["nav", "eval", "svg"]);
    let text = "use crate::sample::Sample;\n// crate::eval in a comment\nuse crate::nav::Replay;\n#[cfg(test)]\nmod tests { use crate::eval; }\n";
    let dir = std::env::temp_dir().join(format!("inav-layers-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("stride.rs");
    std::fs::write(&f, text).unwrap();
    let layer: BTreeMap<&str, u32> = LAYERS.iter().copied().collect();
    let v = against_layers("stride", layer["stride"], &crate_refs(&code(&f)), &layer);
    assert_eq!(v, ["stride (layer 4) uses crate::nav (layer 6)"]);
}

#[test]
fn command_line_modules_import_each_other_without_cycles() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/bin/inav");
    let mut files = Vec::new();
    rust_files(&dir, &mut files);
    let names: Vec<String> = files.iter().map(|f| f.file_stem().unwrap().to_string_lossy().to_string()).collect();
    let edges: BTreeMap<String, Vec<String>> = files
        .iter()
        .zip(&names)
        .map(|(f, n)| (n.clone(), crate_refs(&code(f)).into_iter().filter(|r| names.contains(r) && r != n).collect()))
        .collect();
    assert!(edges.len() >= 5, "{edges:?}");
    assert!(edges.values().flatten().all(|r| r != "main"), "a module imports main.rs: {edges:?}");
    // Depth-first search for a cycle.
    fn visit(n: &str, edges: &BTreeMap<String, Vec<String>>, path: &mut Vec<String>, done: &mut Vec<String>) -> Result<(), String> {
        if let Some(i) = path.iter().position(|p| p == n) {
            return Err(format!("{} -> {n}", path[i..].join(" -> ")));
        }
        if done.iter().any(|d| d == n) {
            return Ok(());
        }
        path.push(n.to_string());
        for m in edges.get(n).into_iter().flatten() {
            visit(m, edges, path, done)?;
        }
        path.pop();
        done.push(n.to_string());
        Ok(())
    }
    let mut done = Vec::new();
    for n in edges.keys() {
        if let Err(cycle) = visit(n, &edges, &mut Vec::new(), &mut done) {
            panic!("circular import in the CLI: {cycle}");
        }
    }
}
