//! The layering of the library, checked, and the absence of import circles anywhere in `src/`.
//!
//! Every source file is read as code: comments and string literals blanked, and every item under
//! a `#[cfg(test)]` removed (a test module by brace matching, a test-only `use` or `fn` as that
//! one item; tests may drive a stage through a whole method). From the code, every module path
//! is collected: `use` trees (`crate::`, `super::`, `self::`, a child module's name) and the
//! `crate::` / `super::` / `self::` / child-module paths in expressions. A path is resolved to
//! the module that defines it, through the `use` declarations of the modules it passes (so
//! `super::FusedNav` in `nav/replay.rs` is an import of `nav/fused`, not of `nav/mod.rs`).
//!
//! The checks work folder by folder. An import from module `a` to module `b` is an edge between
//! the two children of their lowest common folder that hold them (`nav/fused.rs` importing
//! `model/learned_model.rs` is the edge `nav -> model` of `src/`; `nav/fused.rs` importing
//! `nav/smoother.rs` is the edge `fused -> smoother` of `src/nav/`). A folder's `mod.rs` is the
//! folder's face: it declares and re-exports its children, and they may use what it defines, so
//! imports between a folder and its own files are not edges.
//! * Layers: in `src/` (the pipeline's order: samples → signal → attitude → stages → navigation
//!   → evaluation → clients) and in every folder that holds more than one layer, a module imports
//!   only from modules of lower layers ([`LAYERS`], [`FOLDER_LAYERS`]). A folder without a map is
//!   one layer: its files import nothing from each other.
//! * Circles: in every folder of the library and of the command line (`src/bin/inav`), the edges
//!   form no cycle.
//! * Size: no file of `src/` holds more than 700 lines of code (non-blank, non-comment lines
//!   before its test module); a file that grows past it becomes a folder of stages.
#![cfg(not(target_arch = "wasm32"))]
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Layer of each top-level module of the library, lowest first.
const LAYERS: &[(&str, u32)] = &[
    ("sample", 0),
    ("settings", 0),
    ("geo", 1),
    ("hygiene", 1),
    ("w3c", 1),
    ("view", 1),
    ("wmm", 1),
    ("io", 2),
    ("signal", 2),
    ("calibration", 3),
    ("attitude", 3),
    ("heading", 4),
    ("steps", 4),
    ("stride", 4),
    ("position", 4),
    ("foot", 4),
    // Floors from the barometer: a stage beside the position, below the navigation layer.
    ("floor", 4),
    // The floor plan needs only the frames; the synthetic walk comes with its plan.
    ("map", 4),
    ("synthetic", 5),
    ("model", 5),
    ("nav", 6),
    ("eval", 7),
    ("live", 7),
    ("svg", 8),
    ("wasm", 9),
];

/// Layers inside the folders that hold more than one, keyed by the folder's module path (a
/// folder not listed is one layer: its files import nothing from each other).
const FOLDER_LAYERS: &[(&str, &[(&str, u32)])] = &[
    // The Madgwick filter and the gating of its corrections; the stepper pairs samples into updates.
    ("attitude", &[("madgwick", 0), ("gating", 0), ("stepper", 1)]),
    // The plan's indexes and its local axes; the GeoJSON reader building plans on them; the
    // generated plan.
    ("map", &[("index", 0), ("axes", 0), ("geojson", 1), ("synthetic", 2)]),
    // Statistics and the landmark protocols; the scores built on them; the foot-mounted trials;
    // the report over every method.
    (
        "eval",
        &[
            ("stats", 0),
            ("landmarks", 0),
            ("stride_calibration", 0),
            ("step_count", 0),
            ("calibration", 1),
            ("carry_recognition", 1),
            ("distance", 1),
            ("foot_truth", 1),
            ("heading", 1),
            ("foot_trials", 2),
            ("report", 3),
        ],
    ),
    // The shared row and field parsers; one reader per format (the LORD log is an x-io CSV of its own).
    (
        "io",
        &[
            ("csv_rows", 0),
            ("fields", 0),
            ("accel_csv", 1),
            ("footprints", 1),
            ("getsensordata", 1),
            ("msindoor", 1),
            ("pyshoe", 1),
            ("session", 1),
            ("xio", 1),
            ("lord", 2),
        ],
    ),
    // The network: its error, lanes and window stream; the architecture; the weight file; its
    // metadata, the kernel and tract's graph (the reference engine); the network; the model as a
    // method uses it. The data-set builder and the split stand apart.
    (
        "model",
        &[
            ("error", 0),
            ("simd", 0),
            ("stream", 0),
            ("split", 0),
            ("dataset", 0),
            ("arch", 1),
            ("weights", 2),
            ("metadata", 3),
            ("kernel", 3),
            ("tract_graph", 3),
            ("network", 4),
            ("learned_model", 5),
        ],
    ),
    // The methods: the handheld pipeline and the foot-mounted tracker; what runs beside or over
    // them (the whole foot log, the learned methods); the fused filter (which runs the handheld
    // pipeline); the whole-recording replay of any method.
    ("nav", &[("handheld", 0), ("foot_tracker", 0), ("floors", 0), ("foot_log", 1), ("learned", 1), ("fused", 2), ("map_aided", 3), ("replay", 4)]),
    // The map-aided method's stages (src/nav/map_aided/): settings; the particles; their ancestry
    // and the plan's axes, each on the particles.
    ("nav::map_aided", &[("config", 0), ("cloud", 1), ("ancestry", 2), ("axis", 2)]),
    // The fused filter as a folder of stages (src/nav/fused/): its settings and state layout;
    // the prediction models and the aids, each a small
    // accumulator; the smoother; the filter and the path; the method that routes samples.
    (
        "nav::fused",
        &[
            ("config", 0),
            ("layout", 0),
            ("predict", 1),
            ("building", 1),
            ("mag_block", 1),
            ("speed_window", 1),
            ("still", 1),
            ("straight", 1),
            ("trail", 1),
            ("smoother", 2),
            ("ekf", 3),
            ("path", 3),
            ("fused_nav", 4),
        ],
    ),
    // The step clock and sample window; the models that use them.
    ("stride", &[("window", 0), ("pendulum", 1), ("weinberg", 1)]),
    // Drawing and the JS types; the exported classes.
    // The plan handle; the renderer drawing it; the bindings that take both, and the error CDFs
    // in the renderer's colours.
    ("wasm", &[("plan", 0), ("types", 0), ("renderer", 1), ("attitude", 1), ("model", 1), ("navigator", 2), ("replay_binding", 2), ("cdf", 2)]),
];

/// One source file of a crate: its module path (`[]` for the crate root) and its text.
struct Source {
    path: PathBuf,
    module: Vec<String>,
    text: String,
}

/// `text` with comments blanked and string and character literals emptied (newlines kept, so
/// that braces in a `format!` or a doc comment cannot unbalance what follows).
fn blank_comments_and_literals(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    let mut i = 0;
    let keep_newline = |ch: char, out: &mut String| out.push(if ch == '\n' { '\n' } else { ' ' });
    while i < c.len() {
        let prev_ident = i > 0 && ident(c[i - 1]);
        if c[i] == '/' && c.get(i + 1) == Some(&'/') {
            while i < c.len() && c[i] != '\n' {
                out.push(' ');
                i += 1;
            }
        } else if c[i] == '/' && c.get(i + 1) == Some(&'*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    keep_newline(c[i], &mut out);
                    i += 1;
                }
            }
        } else if let Some(hashes) = raw_string_start(&c, i) {
            // Raw string r#"..."#.
            out.push_str("r\"");
            i += hashes + 2;
            while i < c.len() {
                if c[i] == '"' && (0..hashes).all(|h| c.get(i + 1 + h) == Some(&'#')) {
                    i += 1 + hashes;
                    break;
                }
                keep_newline(c[i], &mut out);
                i += 1;
            }
            out.push('"');
        } else if c[i] == '"' {
            out.push('"');
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    out.push(' ');
                    i += 1;
                }
                if i < c.len() {
                    keep_newline(c[i], &mut out);
                    i += 1;
                }
            }
            out.push('"');
            i += 1;
        } else if c[i] == '\'' && (!prev_ident || is_byte_prefix(&c, i)) && (c.get(i + 1) == Some(&'\\') || c.get(i + 2) == Some(&'\'')) {
            // A character literal ('{', '\n', '\u{b0}'); anything else after a quote is a lifetime.
            out.push('\'');
            i += 1;
            if c.get(i) == Some(&'\\') {
                i += 2;
                while i < c.len() && c[i] != '\'' {
                    i += 1;
                }
            } else {
                i += 1;
            }
            out.push_str(" '");
            i += 1;
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// Whether `c[i]` is the `b` of a byte literal's prefix (`b'x'`, `br"x"`).
fn is_byte_prefix(c: &[char], i: usize) -> bool {
    i > 0 && c[i - 1] == 'b' && !(i > 1 && (c[i - 2].is_alphanumeric() || c[i - 2] == '_'))
}

/// The number of `#` of the raw string (`r"`, `r#"`, `br"`) that starts at `c[i]`, if one does.
fn raw_string_start(c: &[char], i: usize) -> Option<usize> {
    let prev_ident = i > 0 && (c[i - 1].is_alphanumeric() || c[i - 1] == '_');
    if c[i] != 'r' || (prev_ident && !is_byte_prefix(c, i)) {
        return None;
    }
    let hashes = c[i + 1..].iter().take_while(|&&ch| ch == '#').count();
    (c.get(i + 1 + hashes) == Some(&'"')).then_some(hashes)
}

/// Whether an attribute (`#[cfg(test)]`, `#[cfg(all(test, ...))]`) compiles its item for tests only.
fn is_test_cfg(attr: &str) -> bool {
    let a: String = attr.chars().filter(|c| !c.is_whitespace()).collect();
    a.starts_with("#[cfg(") && !a.contains("not(test") && a.split(|c: char| !(c.is_alphanumeric() || c == '_')).any(|w| w == "test")
}

/// The end (exclusive) of the bracketed group that opens at `start` (`[`, `(` or `{`).
fn group_end(c: &[char], start: usize) -> usize {
    let mut depth = 0i32;
    for (k, &ch) in c.iter().enumerate().skip(start) {
        match ch {
            '(' | '[' | '{' => depth += 1,
            ')' | ']' | '}' => {
                depth -= 1;
                if depth == 0 {
                    return k + 1;
                }
            }
            _ => {}
        }
    }
    c.len()
}

/// The code of a source file: comments and literals blanked, and every item under a
/// `#[cfg(test)]` removed: a `mod tests { ... }` up to its closing brace, a `use ...;` up to its
/// semicolon, a `fn` up to the end of its body; what follows the item is read again.
fn code(text: &str) -> String {
    let c: Vec<char> = blank_comments_and_literals(text).chars().collect();
    let mut out = c.clone();
    let blank = |out: &mut Vec<char>, from: usize, to: usize| {
        for ch in &mut out[from..to] {
            if *ch != '\n' {
                *ch = ' ';
            }
        }
    };
    let mut i = 0;
    while i + 1 < c.len() {
        if c[i] == '#' && c[i + 1] == '[' {
            let attr_end = group_end(&c, i + 1);
            let attr: String = c[i..attr_end].iter().collect();
            if !is_test_cfg(&attr) {
                i = attr_end;
                continue;
            }
            // Further attributes of the same item, then the item itself.
            let mut j = attr_end;
            loop {
                while j < c.len() && c[j].is_whitespace() {
                    j += 1;
                }
                if j + 1 < c.len() && c[j] == '#' && c[j + 1] == '[' {
                    j = group_end(&c, j + 1);
                } else {
                    break;
                }
            }
            let mut depth = 0i32;
            let mut end = c.len();
            for (k, &ch) in c.iter().enumerate().skip(j) {
                match ch {
                    '(' | '[' | '{' => depth += 1,
                    ')' | ']' => depth -= 1,
                    '}' => {
                        depth -= 1;
                        if depth == 0 {
                            end = k + 1;
                            break;
                        }
                    }
                    ';' if depth == 0 => {
                        end = k + 1;
                        break;
                    }
                    _ => {}
                }
            }
            blank(&mut out, i, end);
            i = end;
        } else {
            i += 1;
        }
    }
    out.into_iter().collect()
}

/// A token of blanked code: an identifier, `::`, or one punctuation character.
fn tokens(code: &str) -> Vec<String> {
    let c: Vec<char> = code.chars().collect();
    let mut t = Vec::new();
    let mut i = 0;
    while i < c.len() {
        if c[i].is_alphanumeric() || c[i] == '_' {
            let s = i;
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            t.push(c[s..i].iter().collect());
        } else if c[i] == ':' && c.get(i + 1) == Some(&':') {
            t.push("::".to_string());
            i += 2;
        } else if c[i].is_whitespace() {
            i += 1;
        } else {
            t.push(c[i].to_string());
            i += 1;
        }
    }
    t
}

fn is_ident(t: &str) -> bool {
    t.chars().next().is_some_and(|c| c.is_alphabetic() || c == '_')
}

/// The leaves of the `use` tree at `t[*i..]`: each leaf's path (below `prefix`) and the name it
/// brings into scope (`None` for a glob).
fn use_tree(t: &[String], i: &mut usize, prefix: Vec<String>, out: &mut Vec<(Vec<String>, Option<String>)>) {
    let mut path = prefix;
    if t.get(*i).map(String::as_str) == Some("::") {
        *i += 1; // `use ::std::...`: a leading `::`.
    }
    loop {
        match t.get(*i).map(String::as_str) {
            Some("{") => {
                *i += 1;
                while *i < t.len() && t[*i] != "}" {
                    use_tree(t, i, path.clone(), out);
                    if t.get(*i).map(String::as_str) == Some(",") {
                        *i += 1;
                    }
                }
                *i += 1;
                return;
            }
            Some("*") => {
                *i += 1;
                out.push((path, None));
                return;
            }
            Some(s) if is_ident(s) => {
                path.push(s.to_string());
                *i += 1;
                if t.get(*i).map(String::as_str) == Some("::") {
                    *i += 1;
                    continue;
                }
                let mut name = path.last().cloned();
                if name.as_deref() == Some("self") {
                    path.pop();
                    name = path.last().cloned();
                }
                if t.get(*i).map(String::as_str) == Some("as") {
                    name = t.get(*i + 1).cloned();
                    *i += 2;
                }
                out.push((path, name));
                return;
            }
            _ => return,
        }
    }
}

/// One module path found in a file: from `module` (the file's module, or an inline module in
/// it), the path as written.
struct Ref {
    module: Vec<String>,
    path: Vec<String>,
    /// The name a `use` brings into `module` (`None` for an expression path or a glob).
    binds: Option<String>,
}

/// Every module path in `code` of the file of module `file_module`, whose child modules are `children`.
fn refs(code: &str, file_module: &[String], children: &BTreeSet<String>) -> Vec<Ref> {
    let t = tokens(code);
    let mut out = Vec::new();
    let mut depth = 0usize;
    let mut inline: Vec<(String, usize)> = Vec::new();
    let module = |inline: &[(String, usize)]| file_module.iter().cloned().chain(inline.iter().map(|(n, _)| n.clone())).collect::<Vec<_>>();
    let mut i = 0;
    while i < t.len() {
        let prev = if i > 0 { t[i - 1].as_str() } else { "" };
        match t[i].as_str() {
            "{" => depth += 1,
            "}" => {
                depth = depth.saturating_sub(1);
                if inline.last().is_some_and(|(_, d)| *d == depth) {
                    inline.pop();
                }
            }
            "mod" if t.get(i + 1).is_some_and(|n| is_ident(n)) && t.get(i + 2).map(String::as_str) == Some("{") => {
                inline.push((t[i + 1].clone(), depth));
                depth += 1;
                i += 3;
                continue;
            }
            "use" if prev != "::" => {
                i += 1;
                let mut leaves = Vec::new();
                use_tree(&t, &mut i, Vec::new(), &mut leaves);
                let m = module(&inline);
                out.extend(leaves.into_iter().map(|(path, binds)| Ref { module: m.clone(), path, binds }));
                continue;
            }
            s if (s == "crate" || s == "super" || s == "self" || (inline.is_empty() && children.contains(s)))
                && prev != "::"
                && prev != "."
                && prev != "mod"
                && t.get(i + 1).map(String::as_str) == Some("::") =>
            {
                let mut path = vec![s.to_string()];
                let mut j = i + 1;
                while t.get(j).map(String::as_str) == Some("::") && t.get(j + 1).is_some_and(|n| is_ident(n)) {
                    path.push(t[j + 1].clone());
                    j += 2;
                }
                out.push(Ref { module: module(&inline), path, binds: None });
                i = j;
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    out
}

/// An import of one module by another, with where it is written.
#[derive(Clone, Debug)]
struct Import {
    from: Vec<String>,
    to: Vec<String>,
    file: String,
    path: String,
}

/// A crate's modules and their imports between each other.
struct Crate {
    modules: BTreeSet<Vec<String>>,
    imports: Vec<Import>,
    /// The number of module paths read (a parser that finds none checks nothing).
    paths_read: usize,
}

/// The source files of the crate rooted at `root_file` (`lib.rs` or a binary's `main.rs`) in `dir`.
fn crate_sources(dir: &Path, root_file: &str, skip: &[&str]) -> Vec<Source> {
    fn walk(dir: &Path, base: &Path, skip: &[&str], out: &mut Vec<PathBuf>) {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
        entries.sort();
        for p in entries {
            let rel = p.strip_prefix(base).unwrap().to_string_lossy().to_string();
            if skip.iter().any(|s| rel == *s) {
                continue;
            }
            if p.is_dir() {
                walk(&p, base, skip, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let mut files = Vec::new();
    walk(dir, dir, skip, &mut files);
    files
        .into_iter()
        .map(|p| {
            let rel = p.strip_prefix(dir).unwrap();
            let mut module: Vec<String> = rel.iter().map(|s| s.to_string_lossy().trim_end_matches(".rs").to_string()).collect();
            if module.last().is_some_and(|l| l == "mod") || rel.to_string_lossy() == root_file {
                module.pop();
            }
            let text = std::fs::read_to_string(&p).unwrap();
            Source { path: p, module, text }
        })
        .collect()
}

/// The crate's import graph: every path resolved to the module that defines what it names.
fn import_graph(sources: &[Source]) -> Crate {
    let modules: BTreeSet<Vec<String>> = sources.iter().map(|s| s.module.clone()).collect();
    let children = |m: &[String]| -> BTreeSet<String> {
        modules.iter().filter(|c| c.len() == m.len() + 1 && c.starts_with(m)).map(|c| c.last().unwrap().clone()).collect()
    };
    // Paths made absolute (from the crate root), with the names each `use` binds in its module.
    let mut absolute: Vec<(usize, Vec<String>, Vec<String>, String)> = Vec::new(); // (source, from module, path, as written)
    let mut bound: BTreeMap<Vec<String>, BTreeMap<String, Vec<String>>> = BTreeMap::new();
    let mut paths_read = 0;
    for (k, s) in sources.iter().enumerate() {
        for r in refs(&code(&s.text), &s.module, &children(&s.module)) {
            let mut base = r.module.clone();
            let mut rest = r.path.as_slice();
            match rest.first().map(String::as_str) {
                Some("crate") => {
                    base.clear();
                    rest = &rest[1..];
                }
                Some("self") => rest = &rest[1..],
                Some("super") => {
                    while rest.first().map(String::as_str) == Some("super") {
                        base.pop();
                        rest = &rest[1..];
                    }
                }
                Some(first) if children(&r.module).contains(first) => {}
                _ => continue, // another crate (std, nalgebra, inertial_nav from the CLI)
            }
            let path: Vec<String> = base.into_iter().chain(rest.iter().cloned()).collect();
            paths_read += 1;
            if let Some(name) = r.binds {
                bound.entry(r.module.clone()).or_default().insert(name, path.clone());
            }
            absolute.push((k, r.module, path, r.path.join("::")));
        }
    }
    // The module that defines what `path` names: its longest module prefix, followed through
    // the `use` declarations of that module (re-exports and imports).
    let resolve = |path: &[String]| -> Vec<String> {
        let mut p = path.to_vec();
        for _ in 0..16 {
            let k = (0..=p.len()).rev().find(|&k| modules.contains(&p[..k])).unwrap_or(0);
            match p.get(k).and_then(|next| bound.get(&p[..k]).and_then(|b| b.get(next))) {
                Some(target) if target.as_slice() != &p[..=k] => p = target.iter().cloned().chain(p[k + 1..].iter().cloned()).collect(),
                _ => return p[..k].to_vec(),
            }
        }
        p
    };
    let file_module = |m: &[String]| -> Vec<String> { (0..=m.len()).rev().map(|k| m[..k].to_vec()).find(|p| modules.contains(p)).unwrap_or_default() };
    let imports = absolute
        .into_iter()
        .map(|(k, from, path, written)| Import { from: file_module(&from), to: resolve(&path), file: sources[k].path.display().to_string(), path: written })
        .filter(|i| i.from != i.to)
        .collect();
    Crate { modules, imports, paths_read }
}

/// An import as an edge between two children of one folder: the folder (module path) and the
/// two children; `None` when one module holds the other (a folder's face and its files).
fn edge(i: &Import) -> Option<(Vec<String>, String, String)> {
    let common = i.from.iter().zip(&i.to).take_while(|(a, b)| a == b).count();
    if common == i.from.len() || common == i.to.len() {
        return None;
    }
    Some((i.from[..common].to_vec(), i.from[common].clone(), i.to[common].clone()))
}

fn folder_name(prefix: &str, folder: &[String]) -> String {
    if folder.is_empty() {
        format!("{prefix}/")
    } else {
        format!("{prefix}/{}/", folder.join("/"))
    }
}

/// Every import against the layers: in `top` (the crate root's map) and `folders` (maps of the
/// folders with more than one layer; a folder without one is a single layer).
fn layer_violations(c: &Crate, prefix: &str, top: &[(&str, u32)], folders: &[(&str, &[(&str, u32)])]) -> Vec<String> {
    let maps: BTreeMap<Vec<String>, BTreeMap<&str, u32>> = std::iter::once((Vec::new(), top.iter().copied().collect()))
        .chain(folders.iter().map(|(f, m)| (f.split("::").map(str::to_string).collect(), m.iter().copied().collect())))
        .collect();
    let mut out = BTreeSet::new();
    // Every child of a mapped folder has a layer.
    for (folder, map) in &maps {
        for m in c.modules.iter().filter(|m| m.len() == folder.len() + 1 && m.starts_with(folder)) {
            if !map.contains_key(m.last().unwrap().as_str()) {
                out.insert(format!("{}{}: has no layer in the map of {}", folder_name(prefix, folder), m.last().unwrap(), folder_name(prefix, folder)));
            }
        }
    }
    for i in &c.imports {
        let Some((folder, a, b)) = edge(i) else { continue };
        let at = folder_name(prefix, &folder);
        match maps.get(&folder) {
            Some(map) => match (map.get(a.as_str()), map.get(b.as_str())) {
                (Some(&la), Some(&lb)) if lb < la => {}
                (Some(&la), Some(&lb)) => {
                    out.insert(format!("{at}: {a} (layer {la}) imports {b} (layer {lb}): {} ({})", i.path, i.file));
                }
                _ => {}
            },
            None => {
                out.insert(format!("{at}: {a} imports {b}, but the folder is one layer (give it a map in FOLDER_LAYERS): {} ({})", i.path, i.file));
            }
        }
    }
    out.into_iter().collect()
}

/// Every import circle, folder by folder: the cycle's modules and, for each step, one path that makes it.
fn circles(c: &Crate, prefix: &str) -> Vec<String> {
    let mut graphs: BTreeMap<Vec<String>, BTreeMap<String, BTreeMap<String, String>>> = BTreeMap::new();
    for i in &c.imports {
        if let Some((folder, a, b)) = edge(i) {
            graphs.entry(folder).or_default().entry(a).or_default().entry(b).or_insert(format!("{} ({})", i.path, i.file));
        }
    }
    let mut out = Vec::new();
    for (folder, g) in &graphs {
        // Strongly connected components (Tarjan); each with more than one module is a circle.
        struct Tarjan<'a> {
            g: &'a BTreeMap<String, BTreeMap<String, String>>,
            index: BTreeMap<&'a str, usize>,
            low: BTreeMap<&'a str, usize>,
            stack: Vec<&'a str>,
            on: BTreeSet<&'a str>,
            sccs: Vec<Vec<&'a str>>,
        }
        impl<'a> Tarjan<'a> {
            fn visit(&mut self, v: &'a str) {
                let n = self.index.len();
                self.index.insert(v, n);
                self.low.insert(v, n);
                self.stack.push(v);
                self.on.insert(v);
                for w in self.g.get(v).into_iter().flat_map(|e| e.keys()) {
                    let w = w.as_str();
                    if !self.index.contains_key(w) {
                        self.visit(w);
                        let lw = self.low[w];
                        let lv = self.low.get_mut(v).unwrap();
                        *lv = (*lv).min(lw);
                    } else if self.on.contains(w) {
                        let iw = self.index[w];
                        let lv = self.low.get_mut(v).unwrap();
                        *lv = (*lv).min(iw);
                    }
                }
                if self.low[v] == self.index[v] {
                    let mut scc = Vec::new();
                    while let Some(w) = self.stack.pop() {
                        self.on.remove(w);
                        scc.push(w);
                        if w == v {
                            break;
                        }
                    }
                    self.sccs.push(scc);
                }
            }
        }
        let mut t = Tarjan { g, index: BTreeMap::new(), low: BTreeMap::new(), stack: Vec::new(), on: BTreeSet::new(), sccs: Vec::new() };
        for v in g.keys() {
            if !t.index.contains_key(v.as_str()) {
                t.visit(v);
            }
        }
        for mut scc in t.sccs.into_iter().filter(|s| s.len() > 1) {
            scc.sort();
            // One cycle through the component, from its first module, by breadth-first search back to it.
            let members: BTreeSet<&str> = scc.iter().copied().collect();
            let start = scc[0];
            let mut prev: BTreeMap<&str, &str> = BTreeMap::new();
            let mut queue = std::collections::VecDeque::from([start]);
            let mut last = start;
            'bfs: while let Some(v) = queue.pop_front() {
                for w in g.get(v).into_iter().flat_map(|e| e.keys()).map(String::as_str).filter(|w| members.contains(w)) {
                    if w == start {
                        last = v;
                        break 'bfs;
                    }
                    if !prev.contains_key(w) {
                        prev.insert(w, v);
                        queue.push_back(w);
                    }
                }
            }
            let mut cycle = vec![last];
            while let Some(&p) = prev.get(cycle.last().unwrap()) {
                cycle.push(p);
            }
            cycle.reverse();
            cycle.push(start);
            let steps: Vec<String> = cycle.windows(2).map(|w| format!("  {} -> {}: {}", w[0], w[1], g[w[0]][w[1]])).collect();
            out.push(format!("{}: {} (component: {})\n{}", folder_name(prefix, folder), cycle.join(" -> "), scc.join(", "), steps.join("\n")));
        }
    }
    out
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// The library: `src/` without the binaries.
fn library(src: &Path) -> Crate {
    import_graph(&crate_sources(src, "lib.rs", &["bin"]))
}

/// The command line: `src/bin/inav/`.
fn command_line(src: &Path) -> Crate {
    import_graph(&crate_sources(&src.join("bin/inav"), "main.rs", &[]))
}

#[test]
fn no_module_imports_from_a_layer_above_it() {
    let lib = library(&src());
    assert!(lib.paths_read > 300, "only {} module paths found: is the parser broken?", lib.paths_read);
    let v = layer_violations(&lib, "src", LAYERS, FOLDER_LAYERS);
    assert!(v.is_empty(), "imports against the layers:\n{}", v.join("\n"));
}

#[test]
fn no_import_circle_anywhere_in_src() {
    let lib = library(&src());
    let cli = command_line(&src());
    assert!(cli.paths_read > 30, "only {} module paths found in the CLI: is the parser broken?", cli.paths_read);
    assert!(cli.imports.iter().all(|i| !i.to.is_empty()), "a CLI module imports main.rs");
    let found: Vec<String> = circles(&lib, "src").into_iter().chain(circles(&cli, "src/bin/inav")).collect();
    assert!(found.is_empty(), "import circles:\n{}", found.join("\n"));
}

#[test]
fn test_items_are_skipped_and_only_they() {
    // A test-only import at the top (as in attitude/madgwick.rs) must not hide the rest of the
    // file; braces in strings and characters must not unbalance the test module's end.
    let text = "use crate::sample::Sample;\n#[cfg(test)]\nuse crate::eval::X;\n/* crate::eval */ // crate::eval\nfn f() { let s = \"crate::eval {\"; let c = '{'; crate::signal::g(); }\n#[cfg(test)]\nfn only_in_tests() { crate::nav::h(); }\n#[cfg(all(test, not(target_arch = \"wasm32\")))]\nmod robustness { fn t() { let _ = format!(\"{{ {}\", '}'); crate::eval::y(); } }\nuse crate::io::Reader;\n#[cfg(not(test))]\nuse crate::geo::Enu;\n#[cfg(test)]\nmod tests {\n    use super::*;\n    #[test]\n    fn t() { crate::nav::z(); }\n}\npub fn after() -> crate::hygiene::Rejection { todo!() }\n";
    let found: Vec<String> = refs(&code(text), &["stride".to_string()], &BTreeSet::new()).into_iter().map(|r| r.path.join("::")).collect();
    assert_eq!(found, ["crate::sample::Sample", "crate::signal::g", "crate::io::Reader", "crate::geo::Enu", "crate::hygiene::Rejection"]);
}

#[test]
fn the_checks_see_a_planted_violation_and_a_planted_circle() {
    let dir = std::env::temp_dir().join(format!("inav-layers-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let write = |rel: &str, text: &str| {
        let p = dir.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    };
    write("lib.rs", "pub mod sample;\npub mod stride;\npub mod nav;\npub mod eval;\n");
    write("sample.rs", "pub struct Sample;\n");
    // A violation after a test-only import, and one in a use tree's braces.
    write("stride/mod.rs", "mod window;\npub use window::Window;\n#[cfg(test)]\nuse crate::eval::Tool;\nuse crate::sample::Sample;\npub fn f() -> crate::nav::Replay { todo!() }\n");
    write("stride/window.rs", "use crate::{sample::Sample, eval::stats};\npub struct Window;\n");
    // Inside nav: the replay (layer 3) may import fused (2), handheld (0) may not; a circle
    // between fused and smoother, one through the face (`super::FusedNav` is fused's), and a
    // clean import of the face's own contract.
    write("nav/mod.rs", "mod fused;\nmod handheld;\nmod replay;\nmod smoother;\npub use fused::FusedNav;\npub use replay::Replay;\npub trait Navigate {}\n");
    write("nav/fused.rs", "use super::smoother::History;\nuse super::Navigate;\npub struct FusedNav;\n");
    write("nav/smoother.rs", "pub struct History;\npub fn s() -> super::FusedNav { todo!() }\n");
    write("nav/handheld.rs", "use super::Navigate;\npub fn h() { let _ = super::Replay::new(); }\n");
    write("nav/replay.rs", "use super::{FusedNav, Navigate};\npub struct Replay;\n");
    write("eval/mod.rs", "pub mod stats;\n");
    write("eval/stats.rs", "use crate::nav::Replay;\nuse crate::stride::Window;\n");
    let c = import_graph(&crate_sources(&dir, "lib.rs", &[]));
    let layers: &[(&str, u32)] = &[("sample", 0), ("stride", 4), ("nav", 6), ("eval", 7)];
    let nav: &[(&str, u32)] = &[("handheld", 0), ("smoother", 0), ("fused", 2), ("replay", 3)];
    let d = dir.display();
    let v = layer_violations(&c, "src", layers, &[("nav", nav)]);
    assert_eq!(
        v,
        [
            format!("src/: stride (layer 4) imports eval (layer 7): crate::eval::stats ({d}/stride/window.rs)"),
            format!("src/: stride (layer 4) imports nav (layer 6): crate::nav::Replay ({d}/stride/mod.rs)"),
            format!("src/nav/: handheld (layer 0) imports replay (layer 3): super::Replay::new ({d}/nav/handheld.rs)"),
            format!("src/nav/: smoother (layer 0) imports fused (layer 2): super::FusedNav ({d}/nav/smoother.rs)"),
        ]
    );
    // A folder without a map is one layer.
    let v = layer_violations(&c, "src", layers, &[]);
    assert!(v.iter().any(|v| v.starts_with("src/nav/: fused imports smoother, but the folder is one layer")), "{v:?}");
    let found = circles(&c, "src");
    assert_eq!(found.len(), 2, "{found:?}");
    assert!(found[0].starts_with("src/: eval -> stride -> eval (component: eval, stride)"), "{found:?}");
    assert!(found[1].starts_with("src/nav/: fused -> smoother -> fused (component: fused, smoother)\n  fused -> smoother: super::smoother::History"), "{found:?}");
    let _ = std::fs::remove_dir_all(&dir);
}


/// Lines of code of a source file as the size rule counts them: non-blank lines that are not
/// only a comment, before its test module (a `#[cfg(test)]` followed by `mod NAME {`).
fn lines_of_code(text: &str) -> usize {
    let lines: Vec<&str> = text.lines().map(str::trim).collect();
    let test_module = (0..lines.len()).find(|&i| {
        lines[i].starts_with("#[cfg(test)]") && lines[i + 1..].iter().find(|l| !l.is_empty()).is_some_and(|l| l.starts_with("mod ") || l.starts_with("pub mod "))
    });
    lines[..test_module.unwrap_or(lines.len())].iter().filter(|l| !l.is_empty() && !l.starts_with("//")).count()
}

/// The most lines of code a file of the product may hold: a file past it is a folder of stages.
const MAX_LINES_OF_CODE: usize = 700;

#[test]
fn no_product_file_over_700_lines_of_code() {
    fn walk(dir: &Path, out: &mut Vec<(PathBuf, usize)>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push((p.clone(), lines_of_code(&std::fs::read_to_string(&p).unwrap())));
            }
        }
    }
    let mut files = Vec::new();
    walk(&src(), &mut files);
    assert!(files.len() > 80, "only {} files under src/", files.len());
    let over: Vec<String> = files.iter().filter(|(_, n)| *n > MAX_LINES_OF_CODE).map(|(p, n)| format!("{}: {n}", p.display())).collect();
    assert!(over.is_empty(), "files over {MAX_LINES_OF_CODE} lines of code:\n{}", over.join("\n"));
    // The rule's own check: a test module and comments do not count, a `#[cfg(test)]` on an
    // import does not end the count, and 701 lines of code are one too many.
    let planted = format!("//! doc\n#[cfg(test)]\nuse std::fmt;\n\n{}#[cfg(test)]\nmod tests {{\n    fn t() {{}}\n}}\n", "let x = 1;\n".repeat(701));
    assert_eq!(lines_of_code(&planted), 703);
}
