//! ARCHITECTURE.md lists every source file of the four crates (the Python binding's too), and
//! only files that exist.

use std::collections::BTreeSet;
use std::path::Path;

fn rust_files(root: &Path, dir: &Path, out: &mut BTreeSet<String>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(root, &path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.insert(
                path.strip_prefix(root)
                    .unwrap()
                    .to_string_lossy()
                    .into_owned(),
            );
        }
    }
}

#[test]
fn architecture_md_lists_every_source_file_and_no_other() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(repo.join("ARCHITECTURE.md")).unwrap();
    let list = &text[text.find("## Every source file").expect("the file list")..];
    let mut missing = Vec::new();
    let mut stale = Vec::new();
    for crate_dir in ["engine/src", "study/src", "cli/src", "python/src"] {
        let root = repo.join(crate_dir);
        let mut files = BTreeSet::new();
        rust_files(&root, &root, &mut files);
        let heading = format!("### `{crate_dir}/`");
        let start = list
            .find(&heading)
            .unwrap_or_else(|| panic!("no {heading}"));
        let section = &list[start + heading.len()..];
        let section = &section[..section.find("\n### ").unwrap_or(section.len())];
        let listed: BTreeSet<String> = section
            .lines()
            .filter_map(|l| l.strip_prefix("| `"))
            .filter_map(|l| l.split('`').next())
            .filter(|f| f.ends_with(".rs"))
            .map(String::from)
            .collect();
        missing.extend(
            files
                .difference(&listed)
                .map(|f| format!("{crate_dir}/{f}")),
        );
        stale.extend(
            listed
                .difference(&files)
                .map(|f| format!("{crate_dir}/{f}")),
        );
    }
    assert!(missing.is_empty(), "not in ARCHITECTURE.md: {missing:#?}");
    assert!(
        stale.is_empty(),
        "in ARCHITECTURE.md but not in the tree: {stale:#?}"
    );
}
