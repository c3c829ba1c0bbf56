//! Nothing silently wrong, nothing lost: run identity, concurrent shards in one folder, signals,
//! planted links, resealed checkpoints.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn grains(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_grains"))
        .args(args)
        .output()
        .expect("grains runs")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("grains-rel-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "failed ({:?}): {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout.clone()).unwrap()
}

fn last_digest(o: &Output) -> String {
    let out = ok(o);
    out.lines()
        .last()
        .and_then(|l| l.strip_prefix("digest "))
        .expect("last line `digest <hex>`")
        .to_string()
}

const BOX: [&str; 6] = ["ensemble", "--numerics", "soft", "--scene", "box", "--set"];

fn ensemble(dir: &Path, replicas: &str, average: &str, extra: &[&str]) -> Output {
    let mut args: Vec<&str> = BOX.to_vec();
    args.extend([
        "n=100",
        "--replicas",
        replicas,
        "--settle",
        "0.2",
        "--average",
        average,
        "--checkpoint-every",
        "0",
        "--out",
        s(dir),
    ]);
    args.extend(extra);
    grains(&args)
}

#[test]
fn a_rerun_with_other_settings_is_refused_naming_the_setting_and_the_original_still_completes() {
    let d = tmp("identity");
    let first = ensemble(&d, "3", "0.5", &[]);
    ok(&first);
    let part = std::fs::read(d.join("part-1-of-1.acc")).unwrap();
    let other = ensemble(&d, "3", "1.0", &[]);
    assert_eq!(other.status.code(), Some(2));
    let err = String::from_utf8_lossy(&other.stderr).to_string();
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("average: 0.5 there, 1 asked"), "{err}");
    // The original command still completes, with the same bytes.
    ok(&ensemble(&d, "3", "0.5", &[]));
    assert_eq!(std::fs::read(d.join("part-1-of-1.acc")).unwrap(), part);
    // With --restart the other settings start over (and give another part).
    ok(&ensemble(&d, "3", "1.0", &["--restart"]));
    assert_ne!(std::fs::read(d.join("part-1-of-1.acc")).unwrap(), part);
}

#[test]
fn four_concurrent_shards_in_one_folder_merge_byte_identically_twenty_times() {
    let root = tmp("shards");
    let one = root.join("one");
    ok(&ensemble(&one, "8", "0.3", &[]));
    let reference = std::fs::read(one.join("part-1-of-1.acc")).unwrap();
    for round in 0..20 {
        let d = root.join(format!("r{round}"));
        let children: Vec<_> = (1..=4)
            .map(|i| {
                let shard = format!("{i}/4");
                let mut args: Vec<String> = BOX.iter().map(|x| x.to_string()).collect();
                for a in [
                    "n=100",
                    "--replicas",
                    "8",
                    "--settle",
                    "0.2",
                    "--average",
                    "0.3",
                    "--checkpoint-every",
                    "0",
                    "--shard",
                    &shard,
                    "--out",
                    s(&d),
                ] {
                    args.push(a.to_string());
                }
                Command::new(env!("CARGO_BIN_EXE_grains"))
                    .args(&args)
                    .args(["--threads", "1"])
                    .stdout(Stdio::null())
                    .stderr(Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        for c in children {
            let o = c.wait_with_output().unwrap();
            assert!(
                o.status.success(),
                "round {round}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
        let parts: Vec<String> = (1..=4)
            .map(|i| s(&d.join(format!("part-{i}-of-4.acc"))).to_string())
            .collect();
        let merged = d.join("merged.acc");
        let mut args = vec!["merge"];
        args.extend(parts.iter().map(|p| p.as_str()));
        args.extend(["--out", s(&merged)]);
        ok(&grains(&args));
        assert_eq!(std::fs::read(&merged).unwrap(), reference, "round {round}");
        let manifest: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("merged.manifest.json")).unwrap())
                .unwrap();
        assert_eq!(manifest["shards"].as_array().unwrap().len(), 4);
    }
}

/// Starts `args`, waits until `progress` holds a file (the run's first checkpoint: it has
/// stepped), sends `signal`, and returns the output. Waiting for evidence instead of a fixed
/// time keeps the test independent of the machine's speed.
fn signalled(args: &[&str], progress: &Path, signal: &str) -> Output {
    let child = Command::new(env!("CARGO_BIN_EXE_grains"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    let stepped = |p: &Path| {
        std::fs::read_dir(p).is_ok_and(|d| {
            d.filter_map(|e| e.ok())
                .any(|e| e.file_name().to_string_lossy().ends_with(".ckpt"))
        })
    };
    while !stepped(progress) {
        assert!(
            started.elapsed().as_secs() < 60,
            "no checkpoint in {}",
            progress.display()
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let pid = child.id().to_string();
    let k = Command::new("kill").args([signal, &pid]).status().unwrap();
    assert!(k.success());
    child.wait_with_output().unwrap()
}

#[test]
fn sigterm_and_sigint_checkpoint_a_run_that_resumes_to_the_uninterrupted_digest() {
    let d = tmp("signal-run");
    let steps = "120000";
    let run = |out: &Path| {
        vec![
            "run".to_string(),
            "--threads".into(),
            "1".into(),
            "--numerics".into(),
            "soft".into(),
            "--scene".into(),
            "incline".into(),
            "--steps".into(),
            steps.into(),
            "--checkpoint-every".into(),
            "0".into(),
            "--out".into(),
            s(out).into(),
        ]
    };
    let straight = last_digest(&grains(
        &run(&d.join("straight"))
            .iter()
            .map(|x| x.as_str())
            .collect::<Vec<_>>(),
    ));
    for (signal, code) in [("-TERM", 143), ("-INT", 130)] {
        let out = d.join(signal);
        let args = run(&out);
        let o = signalled(
            &args.iter().map(|x| x.as_str()).collect::<Vec<_>>(),
            &out,
            signal,
        );
        assert_eq!(
            o.status.code(),
            Some(code),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        let left = err
            .split("--steps ")
            .nth(1)
            .and_then(|t| t.split_whitespace().next())
            .unwrap_or_else(|| panic!("no resume hint: {err}"));
        let resumed = grains(&[
            "resume",
            "--threads",
            "1",
            s(&out.join("state.ckpt")),
            "--steps",
            left,
            "--out",
            s(&out.join("rest")),
        ]);
        assert_eq!(last_digest(&resumed), straight, "{signal}");
    }
}

#[test]
fn sigterm_during_an_ensemble_keeps_its_replicas_and_a_rerun_gives_the_same_part() {
    let d = tmp("signal-ensemble");
    let args = |out: &Path| -> Vec<String> {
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
            "3",
            "--settle",
            "0.5",
            "--average",
            "12",
            "--checkpoint-every",
            "0",
            "--out",
        ]
        .iter()
        .map(|x| x.to_string())
        .chain([s(out).to_string()])
        .collect()
    };
    let straight = d.join("straight");
    ok(&grains(
        &args(&straight)
            .iter()
            .map(|x| x.as_str())
            .collect::<Vec<_>>(),
    ));
    let cut = d.join("cut");
    let o = signalled(
        &args(&cut).iter().map(|x| x.as_str()).collect::<Vec<_>>(),
        &cut.join("replicas"),
        "-TERM",
    );
    assert_eq!(
        o.status.code(),
        Some(143),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(err.contains("rerun the same command"), "{err}");
    let kept = std::fs::read_dir(cut.join("replicas")).unwrap().count();
    assert!(kept > 0, "nothing kept: {err}");
    ok(&grains(
        &args(&cut).iter().map(|x| x.as_str()).collect::<Vec<_>>(),
    ));
    assert_eq!(
        std::fs::read(cut.join("part-1-of-1.acc")).unwrap(),
        std::fs::read(straight.join("part-1-of-1.acc")).unwrap()
    );
}

#[cfg(unix)]
#[test]
fn planted_links_are_replaced_never_followed() {
    let d = tmp("links");
    let outside = d.join("outside.txt");
    std::fs::write(&outside, b"keep me").unwrap();
    let run = d.join("run");
    std::fs::create_dir_all(run.join("frames")).unwrap();
    std::os::unix::fs::symlink(&outside, run.join("state.ckpt")).unwrap();
    std::os::unix::fs::symlink(&outside, run.join("manifest.json")).unwrap();
    // A frame every 0.05 time units: two in 400 steps of the box at t_c/20.
    let run_box = || {
        grains(&[
            "run",
            "--numerics",
            "soft",
            "--scene",
            "box",
            "--set",
            "n=50",
            "--steps",
            "400",
            "--frames",
            "0.05",
            "--out",
            s(&run),
        ])
    };
    ok(&run_box());
    let frames: Vec<PathBuf> = std::fs::read_dir(run.join("frames"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert!(!frames.is_empty());
    // Plant a link at an existing frame's name, and run again over it.
    let frame = frames[0].clone();
    std::fs::remove_file(&frame).unwrap();
    std::os::unix::fs::symlink(&outside, &frame).unwrap();
    std::fs::remove_file(run.join("state.ckpt")).unwrap();
    std::os::unix::fs::symlink(&outside, run.join("state.ckpt")).unwrap();
    ok(&run_box());
    assert_eq!(std::fs::read(&outside).unwrap(), b"keep me");
    for p in [run.join("state.ckpt"), run.join("manifest.json"), frame] {
        let meta = std::fs::symlink_metadata(&p).unwrap();
        assert!(
            meta.file_type().is_file(),
            "{} is not a regular file",
            p.display()
        );
    }
}

#[test]
fn a_resealed_checkpoint_is_validated_like_an_init_file() {
    let d = tmp("reseal");
    let run = d.join("run");
    ok(&grains(&[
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
        s(&run),
    ]));
    let bytes = std::fs::read(run.join("state.ckpt")).unwrap();
    let good = grains::Checkpoint::decode(&bytes).unwrap();
    let message = "radius -1 outside the allowed 0.05 <= r <= 10 d";
    // The checkpoint path: a negative radius, checksum recomputed by encode().
    let mut ck = good.clone();
    ck.body.state.particles.bodies[0].radius = -1.0;
    let bad = d.join("bad.ckpt");
    std::fs::write(&bad, ck.encode()).unwrap();
    let o = grains(&["resume", s(&bad), "--steps", "1", "--out", s(&d.join("x"))]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(err.contains(message), "{err}");
    // The CSV path: the same message.
    ok(&grains(&[
        "export",
        s(&run.join("state.ckpt")),
        "--out",
        s(&d.join("p.csv")),
    ]));
    let csv = std::fs::read_to_string(d.join("p.csv")).unwrap();
    let mut lines: Vec<String> = csv.lines().map(String::from).collect();
    let mut cols: Vec<String> = lines[1].split(',').map(String::from).collect();
    cols[6] = "-1".into();
    lines[1] = cols.join(",");
    std::fs::write(d.join("bad.csv"), lines.join("\n") + "\n").unwrap();
    let o = grains(&[
        "run",
        "--numerics",
        "soft",
        "--scene",
        "box",
        "--set",
        "n=50",
        "--init",
        s(&d.join("bad.csv")),
        "--steps",
        "1",
        "--out",
        s(&d.join("y")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err_csv = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(err_csv.contains(message), "{err_csv}");
    // Every other field a resealed file could break is refused too, never run.
    type Break = fn(&mut grains::Checkpoint);
    let breaks: [(&str, Break); 6] = [
        ("inverse mass", |c| {
            c.body.state.particles.bodies[1].inv_mass = -2.0
        }),
        ("duplicate id", |c| {
            c.body.state.particles.ids[1] = c.body.state.particles.ids[0]
        }),
        ("reference position", |c| {
            c.body.state.ref_pos[2].x = f64::NAN
        }),
        ("n = 51", |c| c.spec.n = 51),
        ("step", |c| c.body.state.step = u64::MAX),
        ("radius 0", |c| {
            c.body.state.particles.bodies[3].radius = 0.0
        }),
    ];
    for (what, f) in breaks {
        let mut ck = good.clone();
        f(&mut ck);
        std::fs::write(&bad, ck.encode()).unwrap();
        let o = grains(&["resume", s(&bad), "--steps", "1", "--out", s(&d.join("z"))]);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{what}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert_eq!(
            String::from_utf8_lossy(&o.stderr).trim().lines().count(),
            1,
            "{what}"
        );
    }
}

/// Every file shipped in golden/ passes the content validators that every read now runs
/// (checkpoints: the state against its spec and each engine attachment; accumulators: header
/// and blocks), so tightening them refused nothing the project ships.
#[test]
fn every_shipped_golden_file_passes_the_content_validators() {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else {
                out.push(p);
            }
        }
    }
    let mut files = Vec::new();
    walk(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../golden"),
        &mut files,
    );
    let (mut checkpoints, mut accumulators) = (0, 0);
    for f in files {
        let bytes = std::fs::read(&f).unwrap();
        match f.extension().and_then(|e| e.to_str()) {
            Some("ckpt") => {
                let ck = grains::Checkpoint::decode(&bytes)
                    .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
                grains::World::restore(&ck).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
                if let Some(a) = ck.attachment(grains::cg::averaging::ATTACHMENT) {
                    let avg = grains::cg::Averaging::decode(a)
                        .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
                    avg.validate_for(&ck.spec).unwrap();
                }
                if let Some(a) = ck.attachment(grains::cg::steady::ATTACHMENT) {
                    grains::cg::steady::SteadyDetector::decode(a)
                        .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
                }
                if let Some(a) = ck.attachment(grains::cg::bracket::ATTACHMENT) {
                    grains::cg::bracket::Reference::decode(a)
                        .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
                }
                checkpoints += 1;
            }
            Some("acc") => {
                grains::cg::Accumulator::decode(&bytes)
                    .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
                accumulators += 1;
            }
            _ => {}
        }
    }
    assert!(checkpoints >= 16 && accumulators >= 6, "{checkpoints} {accumulators}");
}
