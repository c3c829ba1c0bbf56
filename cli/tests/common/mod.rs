//! Helpers shared by the binary's test files: run `grains`, a fresh folder, and the contract of
//! a refusal (exit 2, one line, no panic, within 5 s).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// `grains ARGS`, waited for.
pub fn grains(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_grains"))
        .args(args)
        .output()
        .expect("grains runs")
}

/// A fresh folder for one test, named by the test file, the process and `name`.
pub fn tmp(file: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("grains-{file}-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A path as the `&str` an argument list takes.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Standard error as text.
pub fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// A command that succeeded; returns its standard output.
pub fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "failed ({:?}): {}",
        o.status.code(),
        err(o)
    );
    String::from_utf8(o.stdout.clone()).unwrap()
}

/// A finished command refused as bad input: exit 2, one line on stderr, no panic. Returns the
/// line.
pub fn refused_output(o: &Output, what: &str) -> String {
    let e = err(o);
    assert_eq!(o.status.code(), Some(2), "{what}: {e}");
    assert_eq!(e.trim().lines().count(), 1, "{what}: {e}");
    assert!(!e.contains("panicked"), "{what}: {e}");
    e
}

/// `grains ARGS` must be refused as bad input within 5 s (no hang: it is killed then and the
/// test fails). Returns the line.
pub fn refused(args: &[&str], what: &str) -> String {
    let t = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_grains"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    while child.try_wait().unwrap().is_none() {
        if t.elapsed() > Duration::from_secs(5) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: still running after 5 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    refused_output(&child.wait_with_output().unwrap(), what)
}
