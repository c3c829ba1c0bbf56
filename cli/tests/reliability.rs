//! Nothing silently wrong, nothing lost: run identity, concurrent shards in one folder, signals,
//! planted links, resealed checkpoints.

mod common;
use common::{grains, ok, refused, s};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn tmp(name: &str) -> PathBuf {
    common::tmp("rel", name)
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
            "--overwrite",
            "--out",
            s(&run),
        ])
    };
    // A new run into a folder holding outputs (here the planted links) needs --overwrite,
    // which removes the links themselves, never what they point to.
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
    assert!(
        checkpoints >= 16 && accumulators >= 6,
        "{checkpoints} {accumulators}"
    );
}

/// A small averaging run's checkpoint (with its `cg` attachment) and accumulator.
fn averaging_run(d: &Path) -> (grains::Checkpoint, grains::cg::Accumulator) {
    let run = d.join("avg");
    ok(&grains(&[
        "run",
        "--numerics",
        "soft",
        "--scene",
        "box",
        "--set",
        "n=50",
        "--settle",
        "0.01",
        "--average",
        "1",
        "--sample-every",
        "0.01",
        "--time-blocks",
        "2",
        "--steps",
        "200",
        "--out",
        s(&run),
    ]));
    let ck = grains::Checkpoint::decode(&std::fs::read(run.join("state.ckpt")).unwrap()).unwrap();
    let acc = grains::cg::Accumulator::decode(&std::fs::read(run.join("cg.acc")).unwrap()).unwrap();
    assert!(!acc.blocks.is_empty());
    (ck, acc)
}

/// Issue item 1: a checkpoint whose averaging attachment was changed and resealed (grid
/// period 0, dy 0, y0 NaN, a 4e9 × 4e9 grid, a block's sums cut short) is refused by `resume`
/// with one line (it looped forever, aborted on a 333 GB allocation, or wrote a cg.acc that
/// `fields` refuses).
#[test]
fn a_resealed_averaging_attachment_is_refused_by_resume() {
    use grains::cg::averaging::{Averaging, ATTACHMENT};
    let d = tmp("reseal-cg");
    let (good, _) = averaging_run(&d);
    let avg = Averaging::decode(good.attachment(ATTACHMENT).unwrap()).unwrap();
    type Break = fn(&mut Averaging);
    let breaks: [(&str, Break); 6] = [
        ("period 0", |a| a.acc.header.grid.period = 0.0),
        ("dy 0", |a| a.acc.header.grid.dy = 0.0),
        ("y0 NaN", |a| a.acc.header.grid.y0 = f64::NAN),
        ("nx = ny = 4e9", |a| {
            a.acc.header.grid.nx = 4_000_000_000;
            a.acc.header.grid.ny = 4_000_000_000;
        }),
        ("short sums", |a| {
            a.acc.blocks[0].sums.truncate(21);
        }),
        ("stride 0", |a| a.stride = 0),
    ];
    let bad = d.join("bad.ckpt");
    for (what, f) in breaks {
        let mut a = avg.clone();
        f(&mut a);
        let mut ck = good.clone();
        for (name, bytes) in ck.body.attachments.iter_mut() {
            if name == ATTACHMENT {
                *bytes = a.encode();
            }
        }
        std::fs::write(&bad, ck.encode()).unwrap();
        let err = refused(
            &[
                "resume",
                s(&bad),
                "--steps",
                "3000",
                "--out",
                s(&d.join("x")),
            ],
            what,
        );
        assert!(err.contains("allowed"), "{what}: {err}");
    }
}

/// Issue item 2: accumulators whose content no run writes are refused by `fields` and
/// `merge` (negative dy, period 0, dy 0, NaN sums, 0 samples, a block past the blocks there
/// are, counts near u64::MAX, a huge grid without blocks, a replica total of 2^64 − 1).
#[test]
fn accumulators_out_of_range_are_refused_by_fields_and_merge() {
    use grains::cg::{Accumulator, BlockKind};
    let d = tmp("reseal-acc");
    let (_, good) = averaging_run(&d);
    type Break = fn(&mut Accumulator);
    let breaks: [(&str, Break); 10] = [
        ("negative dy", |a| a.header.grid.dy = -1.0),
        ("period 0", |a| a.header.grid.period = 0.0),
        ("dy 0", |a| a.header.grid.dy = 0.0),
        ("NaN sum", |a| a.blocks[0].sums[3] = f64::NAN),
        ("0 samples", |a| a.blocks[0].samples = 0),
        ("index past the time blocks", |a| a.blocks[0].index = 7),
        ("samples near u64::MAX", |a| {
            a.blocks[0].samples = u64::MAX - 1;
        }),
        ("huge grid, no blocks", |a| {
            a.header.grid.nx = 4_000_000_000;
            a.header.grid.ny = 4_000_000_000;
            a.blocks.clear();
        }),
        ("replica total 2^64 - 1", |a| {
            a.header.kind = BlockKind::Replica { total: u64::MAX };
            a.header.time_blocks = 1;
            a.blocks.truncate(1);
            a.blocks[0].index = 0;
        }),
        ("replica index past the total", |a| {
            a.header.kind = BlockKind::Replica { total: 3 };
            a.header.time_blocks = 1;
            a.blocks.truncate(1);
            a.blocks[0].index = 5;
        }),
    ];
    let bad = d.join("bad.acc");
    for (what, f) in breaks {
        let mut a = good.clone();
        f(&mut a);
        std::fs::write(&bad, a.encode()).unwrap();
        let err = refused(&["fields", s(&bad), "--out", s(&d.join("f"))], what);
        assert!(err.contains("allowed"), "{what}: {err}");
        let err = refused(&["merge", s(&bad), "--out", s(&d.join("m.acc"))], what);
        assert!(err.contains("allowed"), "{what}: {err}");
    }
}

fn small_run(d: &Path, name: &str, scene: &str, extra: &[&str]) -> grains::Checkpoint {
    let run = d.join(name);
    let mut args = vec![
        "run",
        "--numerics",
        "soft",
        "--scene",
        scene,
        "--set",
        "n=100",
        "--steps",
        "10",
        "--out",
        s(&run),
    ];
    args.extend(extra);
    ok(&grains(&args));
    grains::Checkpoint::decode(&std::fs::read(run.join("state.ckpt")).unwrap()).unwrap()
}

/// Issue item 6: resealed checkpoints with bad content (NaN loads, grains overlapping by
/// 1.05 d, an incline without its base, ω or v = 1e300, a box state under a silo spec, a
/// step 5 short of 2^53 asked to run 3000 more, a spec with kn = 1e-300) are refused by
/// `resume` and by `digest`, one line each, before anything runs.
#[test]
fn resealed_checkpoints_with_bad_content_are_refused_before_running() {
    let d = tmp("reseal-content");
    let boxed = small_run(&d, "box", "box", &[]);
    let incline = small_run(&d, "incline", "incline", &[]);
    let wide = small_run(&d, "wide", "box", &["--set", "length=100"]);
    type Break = fn(&mut grains::Checkpoint);
    // (what, on the 100 d box, the change)
    let breaks: [(&str, bool, Break); 7] = [
        ("NaN load", false, |c| {
            c.body.state.particles.loads[4].force.x = f64::NAN
        }),
        ("overlap 1.05 d", false, |c| {
            let p = &mut c.body.state.particles;
            let (a, b) = (p.bodies[0], p.bodies[1]);
            p.bodies[1].pos = a.pos + glam::DVec2::new(a.radius + b.radius - 1.05, 0.0);
        }),
        ("incline without base", false, |c| {
            let p = &mut c.body.state.particles;
            let n = p.n_mobile;
            p.bodies.truncate(n);
            p.loads.truncate(n);
            p.ids.truncate(n);
            p.mass.truncate(n);
            c.body.state.ref_pos.truncate(n);
        }),
        ("omega 1e300", false, |c| {
            c.body.state.particles.bodies[2].omega = 1e300
        }),
        ("v 1e300", false, |c| {
            c.body.state.particles.bodies[2].vel.x = 1e300
        }),
        // A box wider (100 d) than the silo's period (60 d): grains outside it.
        ("box state under a silo spec", true, |c| {
            let mut silo = grains::SceneSpec::builtin("silo").unwrap();
            silo.n = c.spec.n;
            silo.numerics = c.spec.numerics.clone();
            silo.material = c.spec.material.clone();
            c.spec = silo;
        }),
        ("kn 1e-300", false, |c| c.spec.material.kn = 1e-300),
    ];
    let bad = d.join("bad.ckpt");
    for (what, on_wide_box, f) in breaks {
        let mut ck = match (on_wide_box, what) {
            (_, "incline without base") => incline.clone(),
            (true, _) => wide.clone(),
            _ => boxed.clone(),
        };
        f(&mut ck);
        std::fs::write(&bad, ck.encode()).unwrap();
        let out = d.join("x");
        let err = refused(
            &["resume", s(&bad), "--steps", "3000", "--out", s(&out)],
            what,
        );
        let named = match what {
            "NaN load" => "load",
            "overlap 1.05 d" => "overlaps",
            "incline without base" => "no fixed disk",
            "omega 1e300" => "omega",
            "v 1e300" => "speed",
            "box state under a silo spec" => "outside the scene's period",
            _ => "kn",
        };
        assert!(err.contains(named), "{what}: {err}");
        assert!(
            !out.join("state.ckpt").exists(),
            "{what}: no 'last good state' written: {err}"
        );
        refused(&["digest", s(&bad)], what);
    }
    // A run from step 2^53 − 5 would write a checkpoint past the bound: refused up front.
    let mut ck = boxed.clone();
    ck.body.state.step = (1u64 << 53) - 5;
    std::fs::write(&bad, ck.encode()).unwrap();
    let err = refused(
        &[
            "resume",
            s(&bad),
            "--steps",
            "3000",
            "--out",
            s(&d.join("y")),
        ],
        "step 2^53 - 5",
    );
    assert!(err.contains("2^53"), "{err}");
    ok(&grains(&[
        "resume",
        s(&bad),
        "--steps",
        "5",
        "--out",
        s(&d.join("z")),
    ]));
}

/// Issue item 7: runs with no end in sight and unbounded resources are refused at parse time
/// (or before the first step), naming the range.
#[test]
fn resource_limits_are_refused_with_their_range() {
    let d = tmp("limits");
    let o = s(&d);
    let base = ["--numerics", "soft", "--scene", "box", "--set", "n=50"];
    let cases: [(&[&str], &str); 7] = [
        (&["--time", "1e300"], "2^53"),
        (&["--steps", "18446744073709551615"], "2^53"),
        (&["--set", "dt=1e-320", "--time", "1"], "2^53"),
        (&["--steps", "10", "--threads", "3000"], "1..=1024"),
        (&["--time", "1", "--dump", "1e-9"], "--force"),
        (&["--time", "1000", "--frames", "0.01"], "at most 10000"),
        (&["--time", "1000", "--dump", "0.001"], "at most 10000"),
    ];
    for (extra, needle) in cases {
        let mut args = vec!["run"];
        args.extend(base);
        args.extend(extra);
        args.extend(["--out", o]);
        let err = refused(&args, &extra.join(" "));
        assert!(err.contains(needle), "{extra:?}: {err}");
    }
    let err = refused(
        &[
            "ensemble",
            "--numerics",
            "soft",
            "--scene",
            "box",
            "--set",
            "n=50",
            "--replicas",
            "1000000000",
            "--settle",
            "0.1",
            "--average",
            "0.1",
            "--out",
            o,
        ],
        "replicas",
    );
    assert!(err.contains("1..=100000"), "{err}");
    // --force lets a deliberate fine dump through.
    ok(&grains(&[
        "run",
        "--numerics",
        "soft",
        "--scene",
        "box",
        "--set",
        "n=50",
        "--steps",
        "3",
        "--dump",
        "1e-9",
        "--force",
        "--out",
        s(&d.join("forced")),
    ]));
}

/// Issue item 12: the intruder's default height rests on the base whatever its radius; a
/// height given is kept; the built-in intruder rests on its flat base (radius 5, height 5.5).
#[test]
fn the_intruders_default_height_follows_its_radius() {
    let show = |set: &[&str]| {
        let mut args = vec!["scene", "show", "intruder"];
        for kv in set {
            args.extend(["--set", kv]);
        }
        ok(&grains(&args))
    };
    let height = |toml: &str| -> f64 {
        let spec = grains::SceneSpec::from_toml(toml).unwrap();
        spec.geometry.intruder().unwrap().height
    };
    assert_eq!(height(&show(&[])), 5.5);
    assert_eq!(height(&show(&["intruder_radius=8"])), 8.5);
    assert_eq!(height(&show(&["intruder_radius=3"])), 3.5);
    assert_eq!(
        height(&show(&["intruder_height=9", "intruder_radius=3"])),
        9.0
    );
    assert_eq!(
        height(&show(&["intruder_radius=3", "intruder_height=9"])),
        9.0
    );
    // A file that gives the radius and no height rests on the base too.
    let spec = grains::SceneSpec::from_toml(
        "version = 4\nkind = \"intruder\"\n[intruder]\nradius = 8.0\nx = 12.5\n",
    )
    .unwrap();
    assert_eq!(spec.geometry.intruder().unwrap().height, 8.5);
    assert_eq!(
        grains::SceneSpec::builtin("intruder").unwrap(),
        grains::SceneSpec::from_toml(&show(&[])).unwrap()
    );
}
