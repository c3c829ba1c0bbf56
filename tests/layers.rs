//! The engine's files import each other without a circle (ARCHITECTURE.md, "Rules"): every
//! `crate::…` and `super::…` path outside the test modules is an edge from the file that
//! names it to the module it reaches; a module naming its own child (`scene/mod.rs` re-exporting
//! `scene::incline`) is a part of that module, not an edge. A circle means two files that can
//! only be understood together; this test names it.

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
        (1..=path.len())
            .rev()
            .map(|k| path[..k].to_vec())
            .find(|p| modules.contains(p))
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
            if head.ends_with("::") && after.starts_with('{') {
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

#[test]
fn the_engine_has_no_import_circle() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("engine/src");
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
    assert!(
        edges.values().map(BTreeSet::len).sum::<usize>() > 50,
        "the scanner found almost no imports: it is broken"
    );
    if let Some(circle) = find_circle(&edges) {
        let names: Vec<String> = circle.iter().map(|m| m.join("::")).collect();
        panic!("import circle: {} → back to the first", names.join(" → "));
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
    let in_test = references("#[cfg(test)]\nuse crate::b::X;\n", &m("a"), &modules);
    assert!(in_test.is_empty(), "test modules are not edges");
    let mut edges = BTreeMap::new();
    edges.insert(m("a"), [m("b")].into_iter().collect::<BTreeSet<_>>());
    assert_eq!(find_circle(&edges), None);
    edges.insert(m("b"), [m("a")].into_iter().collect());
    assert_eq!(find_circle(&edges), Some(vec![m("a"), m("b")]));
}
