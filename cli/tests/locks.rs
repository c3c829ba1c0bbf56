//! One writer per output folder, and a continuation that is the uninterrupted run: writer locks
//! (run, resume, ensemble shards), a refused rerun that leaves the running one alone, a used
//! folder, planted directory links, the printed `grains resume` line followed as printed, and
//! `reproduce --check`'s file read before any run.

mod common;
use common::{err, grains, ok, s};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn start(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_grains"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("grains starts")
}

fn tmp(name: &str) -> PathBuf {
    common::tmp("lock", name)
}

/// A finished command refused as bad input; returns the line.
fn refused(o: &Output) -> String {
    common::refused_output(o, "")
}

/// `grains` with `args`: refused within 5 s.
fn refused_quickly(args: &[&str]) -> String {
    common::refused(args, &args.join(" "))
}

fn wait_for(path: &Path) {
    let t = Instant::now();
    while !path.exists() {
        assert!(t.elapsed().as_secs() < 120, "no {}", path.display());
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn ensemble_args(out: &Path, average: &str) -> Vec<String> {
    [
        "ensemble",
        "--threads",
        "1",
        "--numerics",
        "soft",
        "--scene",
        "box",
        "--set",
        "n=300",
        "--replicas",
        "2",
        "--settle",
        "0.5",
        "--average",
        average,
        "--checkpoint-every",
        "0",
        "--out",
        s(out),
    ]
    .iter()
    .map(|x| x.to_string())
    .collect()
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(|x| x.as_str()).collect()
}

/// Item 3: twenty refused reruns (other settings) against a running ensemble leave it alone:
/// it completes with the bytes of an ensemble run alone.
#[test]
fn refused_reruns_against_a_running_ensemble_leave_it_to_complete_with_the_same_bytes() {
    let d = tmp("ensemble-refusals");
    let alone = d.join("alone");
    ok(&grains(&strs(&ensemble_args(&alone, "12"))));
    let busy = d.join("busy");
    let running = start(&strs(&ensemble_args(&busy, "12")));
    wait_for(&busy.join("replicas").join("r000000.ckpt"));
    for _ in 0..20 {
        let line = refused_quickly(&strs(&ensemble_args(&busy, "9")));
        assert!(line.contains("being written by PID"), "{line}");
    }
    let o = running.wait_with_output().unwrap();
    ok(&o);
    assert_eq!(
        std::fs::read(busy.join("part-1-of-1.acc")).unwrap(),
        std::fs::read(alone.join("part-1-of-1.acc")).unwrap()
    );
    // Released at the end: the same command runs again (everything finished: nothing to do).
    ok(&grains(&strs(&ensemble_args(&busy, "12"))));
    assert!(!busy.join("shard-1-of-1.lock").exists());
}

fn run_args(out: &Path, seed: &str, extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = [
        "run",
        "--threads",
        "1",
        "--numerics",
        "soft",
        "--scene",
        "box",
        "--set",
        "n=200",
        "--seed",
        seed,
        "--time",
        "1.5",
        "--checkpoint-every",
        "0",
        "--out",
        s(out),
    ]
    .iter()
    .map(|x| x.to_string())
    .collect();
    v.extend(extra.iter().map(|x| x.to_string()));
    v
}

/// Item 8: two runs started together into one folder: one writes, the other is refused; a
/// new run into a used folder is refused, or clears it with --overwrite.
#[test]
fn a_second_writer_and_a_used_folder_are_refused() {
    let d = tmp("two-writers");
    for k in 0..3 {
        let out = d.join(format!("both-{k}"));
        let a = start(&strs(&run_args(&out, "1", &["--series-every", "0.1"])));
        let b = start(&strs(&run_args(&out, "2", &["--series-every", "0.1"])));
        let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
        let codes = [a.status.code(), b.status.code()];
        assert!(
            codes.contains(&Some(0)) && codes.contains(&Some(2)),
            "{codes:?}: {} / {}",
            err(&a),
            err(&b)
        );
        let loser = if a.status.code() == Some(2) { &a } else { &b };
        refused(loser);
        // What is in the folder is the winner's alone.
        let winner = if a.status.code() == Some(0) { &a } else { &b };
        let digest = String::from_utf8_lossy(&winner.stdout)
            .lines()
            .last()
            .unwrap()
            .to_string();
        let manifest: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap())
                .unwrap();
        let state = ok(&grains(&["digest", s(&out.join("state.ckpt"))]));
        assert_eq!(state.trim(), digest.trim_start_matches("digest "));
        assert_eq!(manifest["digest"].as_str().unwrap(), state.trim());
        assert!(!out.join("grains.lock").exists());
    }
    // A used folder: refused naming what it holds; --overwrite clears it.
    let used = d.join("both-0");
    let line = refused_quickly(&strs(&run_args(&used, "3", &["--average", "0.5"])));
    assert!(
        line.contains("series.csv") && line.contains("--overwrite"),
        "{line}"
    );
    ok(&grains(&strs(&run_args(&used, "3", &["--overwrite"]))));
    assert!(!used.join("series.csv").exists());
    assert!(used.join("state.ckpt").exists());
}

/// This host's name as the lock records it.
fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_string())
        .unwrap_or_else(|_| "unknown".into())
}

/// A lock left by a killed process of this host is taken over; one of another host is
/// refused, naming it and how to clear it.
#[cfg(target_os = "linux")]
#[test]
fn a_dead_holders_lock_is_taken_over_and_another_hosts_is_named() {
    let d = tmp("stale-lock");
    let mut gone = Command::new("true").spawn().unwrap();
    let pid = gone.id();
    gone.wait().unwrap();
    let out = d.join("dead");
    std::fs::create_dir_all(&out).unwrap();
    let lock_of = |dir: &Path, pid: u32, start: &str| {
        std::fs::write(
            dir.join("grains.lock"),
            format!(
                "host {}\npid {pid}\nprocess_start {start}\nstarted_unix 1\n",
                host()
            ),
        )
        .unwrap()
    };
    lock_of(&out, pid, "1");
    ok(&grains(&strs(&run_args(&out, "1", &[]))));
    assert!(!out.join("grains.lock").exists());
    // A killed holder not yet reaped (a zombie: this test has not waited for it) is dead too,
    // named by its own start time.
    let mut zombie = Command::new("true").spawn().unwrap();
    let pid = zombie.id();
    let stat = |pid: u32| std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    let fields = |s: String| -> Vec<String> {
        s[s.rfind(')').unwrap() + 1..]
            .split_whitespace()
            .map(String::from)
            .collect()
    };
    while fields(stat(pid))[0] != "Z" {
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let start = fields(stat(pid))[19].clone();
    let unreaped = d.join("unreaped");
    std::fs::create_dir_all(&unreaped).unwrap();
    lock_of(&unreaped, pid, &start);
    ok(&grains(&strs(&run_args(&unreaped, "1", &[]))));
    assert!(!unreaped.join("grains.lock").exists());
    zombie.wait().unwrap();
    let other = d.join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(
        other.join("grains.lock"),
        "host node-elsewhere-17\npid 4242\nprocess_start 7\nstarted_unix 1700000000\n",
    )
    .unwrap();
    let line = refused_quickly(&strs(&run_args(&other, "1", &[])));
    assert!(
        line.contains("node-elsewhere-17") && line.contains("remove"),
        "{line}"
    );
    assert!(!other.join("state.ckpt").exists());
}

/// Item 4: after SIGTERM, the printed `grains resume …` line, followed as printed (into the
/// same DIR), ends as the uninterrupted run: its digest and its series.csv. Other steady or
/// series settings on resume are refused, naming them.
#[cfg(unix)]
#[test]
fn the_printed_continuation_followed_reproduces_the_uninterrupted_digest_and_series() {
    let d = tmp("continuation");
    let args = |out: &Path| -> Vec<String> {
        [
            "run",
            "--threads",
            "1",
            "--numerics",
            "soft",
            "--scene",
            "incline",
            "--steps",
            "120000",
            "--until-steady",
            "--steady-window",
            "2",
            "--steady-tolerance",
            "0.3",
            "--series-every",
            "0.5",
            "--checkpoint-every",
            "0",
            "--out",
            s(out),
        ]
        .iter()
        .map(|x| x.to_string())
        .collect()
    };
    let straight = d.join("straight");
    let o = grains(&strs(&args(&straight)));
    let code = o.status.code();
    let digest_of = |dir: &Path| ok(&grains(&["digest", s(&dir.join("state.ckpt"))]));
    let cut = d.join("cut");
    let child = start(&strs(&args(&cut)));
    wait_for(&cut.join("state.ckpt"));
    let k = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(143), "{}", err(&o));
    let e = err(&o);
    let line = e
        .split('`')
        .nth(1)
        .unwrap_or_else(|| panic!("no continuation: {e}"));
    let words: Vec<&str> = line.split_whitespace().collect();
    assert_eq!(words[0], "grains", "{line}");
    // Other settings than the checkpoint's: refused, naming them.
    let ckpt = cut.join("state.ckpt");
    let other = refused_quickly(&[
        "resume",
        s(&ckpt),
        "--steps",
        "10",
        "--until-steady",
        "--out",
        s(&d.join("other")),
    ]);
    assert!(other.contains("--steady-window"), "{other}");
    let other = refused_quickly(&[
        "resume",
        s(&ckpt),
        "--steps",
        "10",
        "--series-every",
        "0.3",
        "--out",
        s(&d.join("other")),
    ]);
    assert!(other.contains("--series-every"), "{other}");
    let followed = grains(&words[1..]);
    assert_eq!(followed.status.code(), code, "{}", err(&followed));
    assert_eq!(digest_of(&cut), digest_of(&straight));
    assert_eq!(
        std::fs::read_to_string(cut.join("series.csv")).unwrap(),
        std::fs::read_to_string(straight.join("series.csv")).unwrap()
    );
}

/// Item 5: a link planted at DIR/dump, DIR/frames or DIR/replicas is refused; nothing is
/// written into the folder it points to.
#[cfg(unix)]
#[test]
fn planted_directory_links_are_refused_and_nothing_is_written_outside() {
    let d = tmp("dir-links");
    let outside = d.join("outside");
    std::fs::create_dir_all(&outside).unwrap();
    for (name, extra) in [
        ("dump", vec!["--dump", "0.5"]),
        ("frames", vec!["--frames", "0.5"]),
    ] {
        let out = d.join(format!("run-{name}"));
        std::fs::create_dir_all(&out).unwrap();
        std::os::unix::fs::symlink(&outside, out.join(name)).unwrap();
        // A new run: the link is a previous output (refused); --overwrite removes the link.
        refused_quickly(&strs(&run_args(&out, "1", &extra)));
        let mut over = extra.clone();
        over.push("--overwrite");
        ok(&grains(&strs(&run_args(&out, "1", &over))));
        assert!(std::fs::symlink_metadata(out.join(name)).unwrap().is_dir());
        // Resuming into the folder with a link planted there: refused.
        std::fs::remove_dir_all(out.join(name)).unwrap();
        std::os::unix::fs::symlink(&outside, out.join(name)).unwrap();
        let line = refused_quickly(&[
            "resume",
            s(&out.join("state.ckpt")),
            "--time",
            "1",
            "--out",
            s(&out),
        ]);
        assert!(line.contains("is a link"), "{line}");
    }
    let out = d.join("ensemble");
    std::fs::create_dir_all(&out).unwrap();
    std::os::unix::fs::symlink(&outside, out.join("replicas")).unwrap();
    let line = refused_quickly(&strs(&ensemble_args(&out, "0.5")));
    assert!(line.contains("is a link"), "{line}");
    assert_eq!(std::fs::read_dir(&outside).unwrap().count(), 0);
}

/// Item 11: a --out that is not UTF-8 is refused (exit 2, one line), no panic.
#[cfg(unix)]
#[test]
fn a_non_utf8_out_is_refused_without_a_panic() {
    use std::os::unix::ffi::OsStrExt;
    let d = tmp("non-utf8");
    let out = d.join(std::ffi::OsStr::from_bytes(b"bad-\xff-name"));
    let o = Command::new(env!("CARGO_BIN_EXE_grains"))
        .args([
            "run",
            "--numerics",
            "soft",
            "--scene",
            "box",
            "--set",
            "n=50",
            "--steps",
            "10",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let line = refused(&o);
    assert!(line.contains("UTF-8"), "{line}");
}

/// Item 9: `reproduce --check` refuses, before any run, a missing or garbage file, one with no
/// stored verdicts and one of another profile.
#[test]
fn reproduce_check_refuses_an_unusable_file_before_running() {
    let d = tmp("check");
    let out = d.join("out");
    let check = |file: &Path| {
        refused_quickly(&[
            "reproduce",
            "--profile",
            "tiny",
            "--out",
            s(&out),
            "--check",
            s(file),
        ])
    };
    let line = check(&d.join("missing.json"));
    assert!(line.contains("missing.json"), "{line}");
    let garbage = d.join("garbage.json");
    std::fs::write(&garbage, "not json at all").unwrap();
    assert!(check(&garbage).contains("not a fits.json"));
    let empty = d.join("empty.json");
    std::fs::write(&empty, r#"{"profile": "tiny", "claims": []}"#).unwrap();
    assert!(check(&empty).contains("no stored verdicts"));
    let other = d.join("other.json");
    std::fs::write(
        &other,
        r#"{"profile": "paper", "claims": [{"id": "x", "verdict": "pass"}]}"#,
    )
    .unwrap();
    assert!(check(&other).contains("profile paper"));
    assert!(!out.join("cases").exists());
}

/// `reproduce --replicas`/`--average`/`--only`/`--ship`: out of range, malformed, or given to
/// a profile they are no option of, each refused in one line naming the option (and the key
/// and range) before anything runs; in range, the plan carries the counts.
#[test]
fn reproduce_ensemble_options_are_refused_in_one_line_or_planned() {
    let d = tmp("ensemble-options");
    let out = d.join("out");
    let refused = |profile: &str, extra: &[&str]| {
        let mut args = vec!["reproduce", "--profile", profile, "--out", s(&out)];
        args.extend_from_slice(extra);
        refused_quickly(&args)
    };
    for (profile, extra, words) in [
        (
            "ensemble",
            &["--replicas", "silo=1"][..],
            "invalid --replicas silo = 1: allowed an integer from 2 to 2000",
        ),
        (
            "ensemble",
            &["--replicas", "incline=20,intruder=eight"],
            "invalid --replicas intruder = eight: allowed an integer from 2 to 1000",
        ),
        (
            "ensemble",
            &["--replicas", "walls=3"],
            "invalid --replicas = walls: allowed KEY=VALUE",
        ),
        (
            "ensemble",
            &["--average", "intruder=20000"],
            "invalid --average intruder = 20000: allowed a number of time units from 1 to 10000",
        ),
        (
            "paper",
            &["--replicas", "silo=8"],
            "is an option of --profile ensemble",
        ),
        (
            "quick",
            &["--average", "silo=8"],
            "is an option of --profile ensemble",
        ),
        (
            "ensemble",
            &["--only", "silo-11"],
            "invalid --only = silo-11",
        ),
        ("quick", &["--ship", "elsewhere"], "invalid --ship"),
    ] {
        let line = refused(profile, extra);
        assert!(line.contains(words), "{profile} {extra:?}: {line}");
    }
    assert!(!out.join("cases").exists(), "nothing ran");
    // In range: the plan has 20, 8 and 16 replicas per case and the intruder averages 1000.
    let plan = ok(&grains(&[
        "reproduce",
        "--profile",
        "ensemble",
        "--replicas",
        "intruder=8,silo=16",
        "--average",
        "intruder=1000",
        "--plan-only",
        "--out",
        s(&out),
    ]));
    let row = |case: &str| -> Vec<String> {
        plan.lines()
            .find(|l| l.starts_with(&format!("{case} ")))
            .unwrap_or_else(|| panic!("{case}: {plan}"))
            .split_whitespace()
            .map(String::from)
            .collect()
    };
    assert_eq!(row("incline-13.5")[1..4], ["20", "300-2500", "200"]);
    assert_eq!(row("intruder-19")[1..4], ["8", "2800-3800", "1000"]);
    assert_eq!(row("silo-30")[1..4], ["16", "30-300", "100"]);
    assert!(!out.join("cases").exists(), "--plan-only runs nothing");
}

/// Item 13: the small refusals, each exit 2 with one line within 5 s.
#[test]
fn small_bad_inputs_are_refused_in_one_line() {
    let d = tmp("small");
    let run = d.join("run");
    ok(&grains(&strs(&run_args(&run, "1", &["--average", "0.5"]))));
    let ckpt = run.join("state.ckpt");
    // --out a directory: export, merge, render as run and fields.
    let line = refused_quickly(&["export", s(&ckpt), "--out", s(&d)]);
    assert!(line.contains("directory"), "{line}");
    let line = refused_quickly(&["merge", s(&run.join("cg.acc")), "--out", s(&d)]);
    assert!(line.contains("directory"), "{line}");
    refused_quickly(&[
        "fields",
        s(&run.join("cg.acc")),
        "--out",
        s(&d.join("f")),
        "--boundary-distance",
        "nan",
    ]);
    // A CSV init: --init-fixed-type refused; a byte-order mark read; a too large id named.
    let csv = d.join("p.csv");
    ok(&grains(&["export", s(&ckpt), "--out", s(&csv)]));
    let text = std::fs::read_to_string(&csv).unwrap();
    let start = |init: &Path, extra: &[&str]| {
        let mut a = vec![
            "run",
            "--numerics",
            "soft",
            "--scene",
            "box",
            "--init",
            s(init),
            "--steps",
            "5",
        ];
        a.extend(extra);
        grains(&a)
    };
    let line = refused(&start(
        &csv,
        &["--init-fixed-type", "1", "--out", s(&d.join("a"))],
    ));
    assert!(line.contains("--init-fixed-type"), "{line}");
    let bom = d.join("bom.csv");
    std::fs::write(&bom, format!("\u{feff}{text}")).unwrap();
    ok(&start(&bom, &["--out", s(&d.join("b"))]));
    let big = d.join("big.csv");
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let rest = lines[1].split_once(',').unwrap().1.to_string();
    lines[1] = format!("4294967296,{rest}");
    std::fs::write(&big, lines.join("\n")).unwrap();
    let line = refused(&start(&big, &["--out", s(&d.join("c"))]));
    assert!(line.contains("1..=4294967295"), "{line}");
    // Huge numbers in exponent form, not 300 digits.
    let line = refused_quickly(&[
        "run",
        "--scene",
        "box",
        "--set",
        "dt=1e300",
        "--steps",
        "1",
        "--out",
        s(&d.join("e")),
    ]);
    assert!(line.contains("1e300") && line.len() < 400, "{line}");
    // bench --tile on the silo; a missing scene file.
    let line = refused_quickly(&["bench", "--scene", "silo", "--tile", "2", "--steps", "1"]);
    assert!(
        line.contains("--tile") && !line.contains("length"),
        "{line}"
    );
    let line = refused_quickly(&["scene", "show", "/nonexistent.toml"]);
    assert!(line.contains("no such file"), "{line}");
    // A partial average is named by fields.
    let part = d.join("part");
    let o = grains(&strs(&run_args(&part, "1", &["--average", "5"])));
    ok(&o);
    assert!(err(&o).contains("partial average"), "{}", err(&o));
    let f = grains(&["fields", s(&part.join("cg.acc")), "--out", s(&d.join("pf"))]);
    ok(&f);
    assert!(err(&f).contains("partial average"), "{}", err(&f));
}

/// Item 13: duplicate LAMMPS Velocities rows and a fixed type no atom has are refused.
#[test]
fn lammps_duplicates_and_absent_fixed_types_are_refused() {
    let d = tmp("lammps");
    let data = |velocities: &str| {
        format!(
            "LAMMPS data\n\n2 atoms\n1 atom types\n0 20 xlo xhi\n0 20 ylo yhi\n-0.5 0.5 zlo zhi\n\n\
             Atoms # sphere\n\n1 1 1.0 1.2732395447351628 5 5 0\n2 1 1.0 1.2732395447351628 8 5 0\n\nVelocities\n\n{velocities}"
        )
    };
    let file = d.join("dup.data");
    std::fs::write(&file, data("1 0 0 0 0 0 0\n1 1 0 0 0 0 0\n")).unwrap();
    let args = |f: &Path, extra: &[&str]| {
        let mut a: Vec<String> = [
            "run",
            "--numerics",
            "soft",
            "--scene",
            "box",
            "--set",
            "length=20",
            "--init",
            s(f),
            "--steps",
            "5",
            "--out",
            s(&d.join("o")),
        ]
        .iter()
        .map(|x| x.to_string())
        .collect();
        a.extend(extra.iter().map(|x| x.to_string()));
        a
    };
    let line = refused_quickly(&strs(&args(&file, &[])));
    assert!(line.contains("second Velocities row"), "{line}");
    let file = d.join("ok.data");
    std::fs::write(&file, data("1 0 0 0 0 0 0\n2 1 0 0 0 0 0\n")).unwrap();
    let line = refused_quickly(&strs(&args(&file, &["--init-fixed-type", "7"])));
    assert!(line.contains("no atom of type 7"), "{line}");
}
