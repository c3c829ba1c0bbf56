//! The layers of the two library crates and the line between them (ARCHITECTURE.md, "Layers"):
//! every `crate::…` and `super::…` path outside the test modules is an edge from the file that
//! names it to the module it reaches; a module naming its own child (`scene/mod.rs` re-exporting
//! `scene::incline`) is a part of that module, not an edge. Each top-level module has a layer,
//! and an edge may only go down; a circle (two files that can only be understood together)
//! is named. The engine depends on no fitting or analysis crate and does no I/O.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

type Module = Vec<String>;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// `scene/mod.rs` → [scene], `scene/incline.rs` → [scene, incline], `lib.rs` → [].
fn module_of(src: &Path, file: &Path) -> Module {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Module = rel.iter().map(|p| p.to_string_lossy().into()).collect();
    if parts.last().is_some_and(|p| p == "mod" || p == "lib") {
        parts.pop();
    }
    parts
}

/// The names the engine's root re-exports (`engine/src/lib.rs`, `pub use`) and their modules
/// (`the_root_reexports_are_listed` keeps this list whole).
const ROOT_REEXPORTS: &[(&str, &str)] = &[
    ("Checkpoint", "checkpoint"),
    ("EngineError", "error"),
    ("SceneKind", "scene"),
    ("SceneSpec", "scene"),
    ("World", "world"),
    ("WorldState", "world"),
];

/// The module paths a source names: `crate::a::b::{c, d::e}` and `super::x`, resolved against
/// `here`, cut to the longest prefix that is a module.
fn references(text: &str, here: &Module, modules: &BTreeSet<Module>) -> BTreeSet<Module> {
    let code = text.split("#[cfg(test)]").next().unwrap();
    let code: String = code
        .lines()
        .map(|l| l.split("//").next().unwrap())
        .collect::<Vec<_>>()
        .join("\n");
    // `super` of `scene/incline.rs` ([scene, incline]) and of `scene/mod.rs` ([scene]) alike.
    let parent: Module = here[..here.len().saturating_sub(1)].to_vec();
    let resolve = |path: Module| -> Option<Module> {
        // A name the crate root re-exports (`crate::World`) stands for its module.
        let path = match path
            .first()
            .and_then(|n| ROOT_REEXPORTS.iter().find(|r| r.0 == n))
        {
            Some((_, module)) => std::iter::once(module.to_string())
                .chain(path[1..].iter().cloned())
                .collect(),
            None => path,
        };
        (1..=path.len())
            .rev()
            .map(|k| path[..k].to_vec())
            .find(|p| modules.contains(p) && !p.is_empty())
    };
    let mut out = BTreeSet::new();
    for (root, base) in [("crate::", Vec::new()), ("super::", parent)] {
        for (at, _) in code.match_indices(root) {
            let rest = &code[at + root.len()..];
            let head: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                .collect();
            let prefix: Module = base
                .iter()
                .cloned()
                .chain(head.split("::").filter(|s| !s.is_empty()).map(String::from))
                .collect();
            let after = &rest[head.len()..];
            if (head.is_empty() || head.ends_with("::")) && after.starts_with('{') {
                let group = &after[1..after.find('}').unwrap_or(after.len())];
                for item in group.split(',') {
                    let item = item.split_whitespace().next().unwrap_or("");
                    if item.is_empty() || item == "self" {
                        continue;
                    }
                    let mut path = prefix.clone();
                    path.extend(item.split("::").map(String::from));
                    out.extend(resolve(path));
                }
            }
            out.extend(resolve(prefix));
        }
    }
    out
}

/// A circle of the graph, if it has one (depth-first search: a module met again while it is
/// still on the path closes a circle).
fn find_circle(edges: &BTreeMap<Module, BTreeSet<Module>>) -> Option<Vec<Module>> {
    fn visit(
        m: &Module,
        edges: &BTreeMap<Module, BTreeSet<Module>>,
        done: &mut BTreeMap<Module, bool>,
        path: &mut Vec<Module>,
    ) -> Option<Vec<Module>> {
        match done.get(m) {
            Some(true) => return None,
            Some(false) => {
                let start = path.iter().position(|p| p == m).unwrap();
                return Some(path[start..].to_vec());
            }
            None => {}
        }
        done.insert(m.clone(), false);
        path.push(m.clone());
        for to in edges.get(m).into_iter().flatten() {
            if let Some(circle) = visit(to, edges, done, path) {
                return Some(circle);
            }
        }
        path.pop();
        done.insert(m.clone(), true);
        None
    }
    let mut done = BTreeMap::new();
    edges
        .keys()
        .find_map(|m| visit(m, edges, &mut done, &mut Vec::new()))
}

/// The engine's top-level modules from the bottom up: a module imports only modules of lower
/// layers. A module missing here fails the test, so the table (and ARCHITECTURE.md's diagram,
/// which draws it) stays whole.
const ENGINE_LAYERS: &[&[&str]] = &[
    &["error", "rng", "stats"],
    &["material", "domain"],
    &["particles"],
    &["integrator", "contact", "neighbors"],
    &["numerics", "exit", "forces", "wall_drive"],
    &["world"],
    &["digest", "scene"],
    &["state_check"],
    &["branch", "checkpoint"],
    &["cg"],
    &["observe", "ensemble", "validation"],
];

/// The study crate's top-level modules from the bottom up (it sits above the whole engine).
const STUDY_LAYERS: &[&[&str]] = &[
    &["rheology", "plane_shear"],
    &["ensemble_stats"],
    &["reproduce"],
];

/// Every edge between two top-level modules of the crate in `dir` (the root, `lib.rs`, names
/// everything and is left out), after checking the whole graph has no circle.
fn top_level_edges(dir: &str) -> BTreeSet<(String, String)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let modules: BTreeSet<Module> = files.iter().map(|f| module_of(&src, f)).collect();
    let mut edges: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    for f in &files {
        let here = module_of(&src, f);
        let text = std::fs::read_to_string(f).unwrap();
        for to in references(&text, &here, &modules) {
            // A module naming itself or its own descendants is one unit.
            if !to.starts_with(&here) {
                edges.entry(here.clone()).or_default().insert(to);
            }
        }
    }
    if let Some(circle) = find_circle(&edges) {
        let names: Vec<String> = circle.iter().map(|m| m.join("::")).collect();
        panic!(
            "{dir}: import circle: {} → back to the first",
            names.join(" → ")
        );
    }
    let mut top = BTreeSet::new();
    for (from, tos) in &edges {
        for to in tos {
            if let (Some(a), Some(b)) = (from.first(), to.first()) {
                if a != b {
                    top.insert((a.clone(), b.clone()));
                }
            }
        }
    }
    top
}

/// The edges that go sideways or up in `layers`, and the modules `layers` does not list.
fn layer_violations(edges: &BTreeSet<(String, String)>, layers: &[&[&str]]) -> Vec<String> {
    let layer = |m: &str| layers.iter().position(|l| l.contains(&m));
    let mut bad = Vec::new();
    for (from, to) in edges {
        match (layer(from), layer(to)) {
            (Some(a), Some(b)) if b < a => {}
            (Some(_), Some(_)) => bad.push(format!("{from} → {to} does not go down a layer")),
            (None, _) => bad.push(format!("{from} is in no layer")),
            (_, None) => bad.push(format!("{to} is in no layer")),
        }
    }
    bad
}

/// A crate's imports go only down its `layers`, and every top-level module file of it is in
/// the table (those importing nothing too).
fn check_layers(dir: &str, layers: &[&[&str]], min_edges: usize) {
    let edges = top_level_edges(dir);
    assert!(
        edges.len() >= min_edges,
        "{dir}: the scanner found almost no imports: it is broken"
    );
    let bad = layer_violations(&edges, layers);
    assert!(bad.is_empty(), "{dir} layers: {bad:#?}");
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    for entry in std::fs::read_dir(&src).unwrap() {
        let name = entry
            .unwrap()
            .file_name()
            .to_string_lossy()
            .replace(".rs", "");
        let listed = layers.iter().any(|l| l.contains(&name.as_str()));
        assert!(listed || name == "lib", "{dir}/{name} is in no layer");
    }
}

#[test]
fn the_engine_imports_only_down_its_layers() {
    check_layers("engine/src", ENGINE_LAYERS, 41);
}

#[test]
fn the_study_imports_only_down_its_layers() {
    check_layers("study/src", STUDY_LAYERS, 1);
}

/// `ROOT_REEXPORTS` is what engine/src/lib.rs re-exports, so a path through the root is an
/// edge to the module behind it.
#[test]
fn the_root_reexports_are_listed() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("engine/src/lib.rs");
    let lib = std::fs::read_to_string(path).unwrap();
    let mut found = Vec::new();
    for line in lib.lines().filter_map(|l| l.strip_prefix("pub use ")) {
        let line = line.trim_end_matches(';');
        let (module, names) = line.split_once("::").unwrap();
        for name in names.trim_matches(|c| c == '{' || c == '}').split(',') {
            found.push((name.trim().to_string(), module.to_string()));
        }
    }
    found.sort();
    let mut listed: Vec<(String, String)> = ROOT_REEXPORTS
        .iter()
        .map(|(n, m)| (n.to_string(), m.to_string()))
        .collect();
    listed.sort();
    assert_eq!(found, listed);
}

/// Source text of a crate outside its test modules, comments removed.
fn code_of(dir: &str) -> Vec<(PathBuf, String)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files
        .into_iter()
        .map(|f| {
            let text = std::fs::read_to_string(&f).unwrap();
            let code = text.split("#[cfg(test)]").next().unwrap();
            let code: Vec<&str> = code
                .lines()
                .map(|l| l.split("//").next().unwrap())
                .collect();
            (f, code.join("\n"))
        })
        .collect()
}

/// The `[dependencies]` names of a crate's Cargo.toml.
fn dependencies(dir: &str) -> BTreeSet<String> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(dir)
        .join("Cargo.toml");
    let manifest: toml::Table = std::fs::read_to_string(path).unwrap().parse().unwrap();
    manifest
        .get("dependencies")
        .and_then(|d| d.as_table())
        .map(|d| d.keys().cloned().collect())
        .unwrap_or_default()
}

/// The line between the crates: the engine links no fitting, plotting or CLI crate and never
/// the study; neither library reads files, the clock or the environment.
#[test]
fn the_crate_boundary_holds() {
    let engine_allowed = [
        "glam",
        "rand_chacha",
        "rand_core",
        "bincode",
        "serde",
        "toml",
        "libm",
        "blake3",
        "rayon",
    ];
    for dep in dependencies("engine") {
        assert!(
            engine_allowed.contains(&dep.as_str()),
            "engine/Cargo.toml depends on {dep}: the engine takes only {engine_allowed:?}"
        );
    }
    assert!(dependencies("study").contains("grains"));
    let study_allowed = [
        "grains",
        "serde",
        "bincode",
        "libm",
        "levenberg-marquardt",
        "nalgebra",
    ];
    for dep in dependencies("study") {
        assert!(
            study_allowed.contains(&dep.as_str()),
            "study/Cargo.toml depends on {dep}: the study takes only {study_allowed:?} (no \
             plotting, no CLI)"
        );
    }
    assert!(!dependencies("engine").contains("grains-study"));
    let forbidden = [
        "std::fs",
        "std::net",
        "std::process",
        "std::env",
        "Instant",
        "SystemTime",
        "File::",
        "println!",
        "eprintln!",
    ];
    for dir in ["engine/src", "study/src"] {
        for (file, code) in code_of(dir) {
            for word in forbidden {
                assert!(
                    !code.contains(word),
                    "{} uses {word}: the libraries do no I/O and read no clock",
                    file.display()
                );
            }
        }
    }
    for (file, code) in code_of("engine/src") {
        assert!(
            !code.contains("grains_study"),
            "{} names the study crate: the engine is below it",
            file.display()
        );
    }
}

/// The scanner reads the paths a file names, and a planted circle is found (so the test
/// above can fail).
#[test]
fn the_scanner_finds_a_planted_circle() {
    let m = |s: &str| -> Module {
        s.split("::")
            .filter(|p| !p.is_empty())
            .map(String::from)
            .collect()
    };
    let modules: BTreeSet<Module> = [m(""), m("a"), m("b")].into_iter().collect();
    let a = references("use crate::b::{Thing, other};\n", &m("a"), &modules);
    let b = references("fn f() { super::a::g() }\n", &m("b"), &modules);
    assert_eq!(a, [m("b")].into_iter().collect());
    assert_eq!(b, [m("a")].into_iter().collect());
    // A group at the root and a name the root re-exports are edges too.
    let with_world: BTreeSet<Module> = [m(""), m("a"), m("b"), m("world")].into_iter().collect();
    let grouped = references("use crate::{b::Thing, World};\n", &m("a"), &with_world);
    assert_eq!(grouped, [m("b"), m("world")].into_iter().collect());
    let in_test = references("#[cfg(test)]\nuse crate::b::X;\n", &m("a"), &modules);
    assert!(in_test.is_empty(), "test modules are not edges");
    let mut edges = BTreeMap::new();
    edges.insert(m("a"), [m("b")].into_iter().collect::<BTreeSet<_>>());
    assert_eq!(find_circle(&edges), None);
    edges.insert(m("b"), [m("a")].into_iter().collect());
    assert_eq!(find_circle(&edges), Some(vec![m("a"), m("b")]));
}
