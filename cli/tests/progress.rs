//! Progress off a terminal: `--log-every SECONDS` sets how often a run writes its progress line
//! to a batch log (standard error not a terminal), and a value outside 1..=86400 is refused on
//! every command that takes it.

mod common;

use common::{refused, s, tmp};
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn log_every_one_second_writes_a_progress_line_each_second() {
    let d = tmp("progress", "log-every");
    let out = d.join("run");
    // A run far longer than the test: it is stopped (SIGTERM) once three lines have come.
    let mut child = Command::new(env!("CARGO_BIN_EXE_grains"))
        .args([
            "run",
            "--scene",
            "incline",
            "--numerics",
            "soft",
            "--threads",
            "1",
            "--steps",
            "100000000",
            "--log-every",
            "1",
            "--out",
            s(&out),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let mut seen: Vec<(Instant, String)> = Vec::new();
    while seen.len() < 3 {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "fewer than 3 progress lines in 60 s: {seen:?}"
        );
        let line = lines.next().expect("stderr open").unwrap();
        if line.starts_with("run: ") && line.contains("ETA") {
            seen.push((Instant::now(), line));
        }
    }
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .unwrap()
        .success());
    let rest: Vec<String> = lines.map_while(Result::ok).collect();
    assert_eq!(child.wait().unwrap().code(), Some(143), "{rest:?}");
    // One line per interval: none sooner than the second asked for (the loop checks the clock
    // after each chunk of steps, so a line may come later, never earlier).
    for pair in seen.windows(2) {
        let gap = pair[1].0 - pair[0].0;
        assert!(
            gap >= Duration::from_millis(900),
            "lines {gap:?} apart: {seen:?}"
        );
    }
    // Each line names the run, its progress and the time left.
    for (_, line) in &seen {
        assert!(
            line.contains("steps") && line.contains("particle-steps/s"),
            "{line}"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn log_every_outside_one_second_to_one_day_is_refused_on_every_command() {
    let d = tmp("progress", "refused");
    let out = d.join("x");
    for value in ["0", "86401", "1.5", "-1"] {
        for command in [
            vec!["run", "--scene", "box", "--steps", "1"],
            vec!["resume", "missing.ckpt", "--steps", "1"],
            vec![
                "ensemble",
                "--scene",
                "box",
                "--replicas",
                "1",
                "--settle",
                "1",
                "--average",
                "1",
            ],
            vec!["reproduce", "--profile", "tiny"],
        ] {
            // `=`: clap takes a bare `-1` for an option.
            let flag = format!("--log-every={value}");
            let mut args = command.clone();
            args.extend(["--out", s(&out), &flag]);
            let line = refused(&args, &format!("{} --log-every {value}", command[0]));
            assert!(
                line.contains("--log-every") && line.contains("1..=86400"),
                "{}: {line}",
                command[0]
            );
        }
    }
    assert!(!out.exists(), "a refused command wrote {}", out.display());
    let _ = std::fs::remove_dir_all(&d);
}
