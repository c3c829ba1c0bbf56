//! Provenance of the binary (commit, dirty flag, rustc version, target, build profile), read at
//! build time so that every manifest and report can say which build made it. Outside a git
//! checkout (a source tarball) the commit reads "unknown"; nothing here feeds the state.

use std::process::Command;

fn output(cmd: &str, args: &[&str]) -> Option<String> {
    let out = Command::new(cmd).args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let commit = output("git", &["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into());
    // Dirty: tracked files changed since the commit (untracked scratch files do not count).
    let dirty = output("git", &["status", "--porcelain", "--untracked-files=no"])
        .map(|s| if s.is_empty() { "false" } else { "true" })
        .unwrap_or("unknown");
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let rustc_version = output(&rustc, &["--version"]).unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=GRAINS_COMMIT={commit}");
    println!("cargo:rustc-env=GRAINS_DIRTY={dirty}");
    println!("cargo:rustc-env=GRAINS_RUSTC={rustc_version}");
    println!(
        "cargo:rustc-env=GRAINS_TARGET={}",
        std::env::var("TARGET").unwrap_or_default()
    );
    // Rebuild the record when the commit moves or any source of either crate changes.
    for path in [
        "../.git/HEAD",
        "../.git/logs/HEAD",
        "../.git/index",
        "src",
        "../engine/src",
    ] {
        println!("cargo:rerun-if-changed={path}");
    }
}
