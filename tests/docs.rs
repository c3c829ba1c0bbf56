//! The documentation as users get it: README.md stays a short front page, every relative link
//! of README.md and docs/*.md leads to a file of the repository, no text of the repository cites
//! material outside it, and the reference pages carry no session-by-session history (that is
//! docs/history.md's).

use std::path::{Path, PathBuf};

/// The most lines README.md may have: what it is, install, a first run, the two commands, a map
/// of the commands and where to read on; everything else lives in docs/.
const README_MAX_LINES: usize = 150;

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Every file under `dir` whose name ends in one of `extensions`, skipping build output,
/// version control and hidden folders.
fn files(dir: &Path, extensions: &[&str], out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if path.is_dir() {
            if !(name.starts_with('.') || name == "target") {
                files(&path, extensions, out);
            }
        } else if extensions.iter().any(|e| name.ends_with(&format!(".{e}"))) {
            out.push(path);
        }
    }
}

/// README.md, ARCHITECTURE.md and docs/*.md.
fn pages() -> Vec<PathBuf> {
    let mut pages = vec![repo().join("README.md"), repo().join("ARCHITECTURE.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(repo().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    pages.extend(docs);
    pages
}

/// The targets of a page's Markdown links and images, `[text](target)`, in order.
fn link_targets(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(at) = rest.find("](") {
        rest = &rest[at + 2..];
        if let Some(end) = rest.find(')') {
            // `[a](b "title")`: the target is the first word.
            let target = rest[..end].split_whitespace().next().unwrap_or("");
            out.push(target.to_string());
        }
    }
    out
}

/// `a/b/../c` as `a/c`, without touching the file system (the file may be missing).
fn normalised(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for part in path.components() {
        match part {
            std::path::Component::ParentDir => {
                out.pop();
            }
            std::path::Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

fn relative(path: &Path) -> String {
    path.strip_prefix(repo())
        .unwrap()
        .to_string_lossy()
        .into_owned()
}

#[test]
fn readme_is_a_short_front_page() {
    let text = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let lines = text.lines().count();
    assert!(
        lines <= README_MAX_LINES,
        "README.md has {lines} lines, at most {README_MAX_LINES}: move reference to docs/"
    );
    // The two commands the front page promises.
    for command in [
        "cargo run --release -p grains-cli -- reproduce --profile quick",
        "cargo test --workspace --release",
    ] {
        assert!(text.contains(command), "README.md lacks `{command}`");
    }
}

#[test]
fn every_relative_link_of_the_docs_leads_to_a_file() {
    let mut broken = Vec::new();
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        for target in link_targets(&text) {
            if target.is_empty()
                || target.starts_with('#')
                || target.contains("://")
                || target.starts_with("mailto:")
            {
                continue;
            }
            let file = target.split('#').next().unwrap();
            let resolved = normalised(&page.parent().unwrap().join(file));
            if !resolved.exists() {
                broken.push(format!("{}: {target}", relative(&page)));
            }
        }
    }
    assert!(broken.is_empty(), "links to missing files: {broken:#?}");
}

#[test]
fn no_text_of_the_repository_cites_material_users_do_not_have() {
    // Spelled in pieces so that this file does not name them itself.
    let outside = [["reference", ".md"].concat(), ["..", "/shared"].concat()];
    let mut texts = Vec::new();
    files(repo(), &["md", "rs", "py", "sh", "toml", "cff"], &mut texts);
    let mut hits = Vec::new();
    for path in texts {
        let Ok(text) = std::fs::read_to_string(&path) else {
            continue;
        };
        for needle in &outside {
            for (n, line) in text.lines().enumerate() {
                if line.contains(needle.as_str()) {
                    hits.push(format!("{}:{}: {}", relative(&path), n + 1, line.trim()));
                }
            }
        }
    }
    assert!(
        hits.is_empty(),
        "cite the original papers instead: {hits:#?}"
    );
}

#[test]
fn reference_pages_carry_no_session_history() {
    // "the twelfth session", "last session": how a figure was reached belongs in
    // docs/history.md; a reference page says what exists and what it measured.
    let ordinals = [
        "first",
        "second",
        "third",
        "fourth",
        "fifth",
        "sixth",
        "seventh",
        "eighth",
        "ninth",
        "tenth",
        "eleventh",
        "twelfth",
        "thirteenth",
        "fourteenth",
        "fifteenth",
        "sixteenth",
        "seventeenth",
        "eighteenth",
        "nineteenth",
        "twentieth",
        "this",
        "last",
        "previous",
    ];
    let mut hits = Vec::new();
    for page in pages() {
        if page.ends_with("docs/history.md") {
            continue;
        }
        let text = std::fs::read_to_string(&page).unwrap().to_lowercase();
        for (n, line) in text.lines().enumerate() {
            let words: Vec<&str> = line
                .split(|c: char| !c.is_alphanumeric())
                .filter(|w| !w.is_empty())
                .collect();
            if words
                .windows(2)
                .any(|w| w[1].starts_with("session") && ordinals.contains(&w[0]))
            {
                hits.push(format!("{}:{}: {}", relative(&page), n + 1, line.trim()));
            }
        }
    }
    assert!(hits.is_empty(), "move these to docs/history.md: {hits:#?}");
}
