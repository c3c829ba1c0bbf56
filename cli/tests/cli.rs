//! The CLI contract: names, outputs, exit codes, restart equality through files.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn grains(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_grains"))
        .args(args)
        .output()
        .expect("grains runs")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("grains-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn last_digest(o: &Output) -> String {
    assert!(
        o.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let out = String::from_utf8(o.stdout.clone()).unwrap();
    let line = out.lines().last().expect("some output");
    let hex = line
        .strip_prefix("digest ")
        .expect("last line is `digest <hex>`");
    assert_eq!(hex.len(), 64);
    hex.to_string()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn run_equals_run_plus_resume_for_one_and_two_threads() {
    let d = tmp("resume");
    let (full, half, rest) = (d.join("full"), d.join("half"), d.join("rest"));
    let mut digests = Vec::new();
    for threads in ["1", "2"] {
        let a = grains(&[
            "run",
            "--threads",
            threads,
            "--scene",
            "box",
            "--steps",
            "20000",
            // The second pass reruns into the first's folder.
            "--overwrite",
            "--out",
            s(&full),
        ]);
        let b = grains(&[
            "run",
            "--threads",
            threads,
            "--scene",
            "box",
            "--steps",
            "10000",
            // The second pass reruns into the first's folder.
            "--overwrite",
            "--out",
            s(&half),
        ]);
        last_digest(&b);
        let ck = half.join("state.ckpt");
        let c = grains(&[
            "resume",
            "--threads",
            threads,
            s(&ck),
            "--steps",
            "10000",
            "--out",
            s(&rest),
        ]);
        let (da, dc) = (last_digest(&a), last_digest(&c));
        assert_eq!(da, dc, "{threads} threads");
        let dg = grains(&["digest", s(&full.join("state.ckpt"))]);
        assert_eq!(String::from_utf8(dg.stdout).unwrap().trim(), da);
        let manifest: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(full.join("manifest.json")).unwrap())
                .unwrap();
        assert_eq!(manifest["digest"], da.as_str());
        assert_eq!(manifest["steps"], 20000);
        assert_eq!(manifest["n_mobile"], 600);
        for key in [
            "command",
            "scene",
            "seed",
            "time",
            "kinetic_energy",
            "mean_velocity",
        ] {
            assert!(!manifest[key].is_null(), "manifest lacks {key}");
        }
        let provenance = &manifest["provenance"];
        for key in ["engine_version", "commit", "dirty", "rustc", "target"] {
            assert!(provenance[key].is_string(), "provenance lacks {key}");
        }
        assert_eq!(provenance["build_profile"], "release");
        digests.push(da);
    }
    assert_eq!(digests[0], digests[1], "thread count changed the bits");
}

fn assert_bad_input(o: &Output, needle: &str) {
    assert_eq!(
        o.status.code(),
        Some(2),
        "stderr: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let err = String::from_utf8(o.stderr.clone()).unwrap();
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.contains(needle), "`{needle}` not in: {err}");
}

#[test]
fn bad_input_exits_2_with_one_line_naming_the_field() {
    let d = tmp("bad");
    let out = s(&d);
    assert_bad_input(
        &grains(&[
            "run",
            "--scene",
            "box",
            "--set",
            "nonsense=1",
            "--steps",
            "1",
            "--out",
            out,
        ]),
        "nonsense",
    );
    assert_bad_input(
        &grains(&[
            "run",
            "--scene",
            "box",
            "--set",
            "friction=-1",
            "--steps",
            "1",
            "--out",
            out,
        ]),
        "friction",
    );
    assert_bad_input(
        &grains(&[
            "run",
            "--scene",
            "box",
            "--set",
            "dt_over_tc=0.5",
            "--steps",
            "1",
            "--out",
            out,
        ]),
        "t_c",
    );
    assert_bad_input(
        &grains(&[
            "run",
            "--scene",
            "silo",
            "--set",
            "orifice=2",
            "--steps",
            "1",
            "--out",
            out,
        ]),
        "orifice",
    );
    assert_bad_input(
        &grains(&[
            "run",
            "--scene",
            "silo",
            "--set",
            "orifice=60",
            "--steps",
            "1",
            "--out",
            out,
        ]),
        "orifice",
    );
    assert_bad_input(
        &grains(&[
            "run", "--scene", "incline", "--set", "theta=90", "--steps", "1", "--out", out,
        ]),
        "theta",
    );
    assert_bad_input(
        &grains(&["run", "--scene", "nowhere", "--steps", "1", "--out", out]),
        "--scene",
    );
    let junk = d.join("junk.ckpt");
    std::fs::write(&junk, b"GRAINSCK\x02\x00\x00\x00garbage").unwrap();
    assert_bad_input(&grains(&["digest", s(&junk)]), "truncated");
    // A format-1 file (the old friction law) is refused with what changed.
    std::fs::write(&junk, b"GRAINSCK\x01\x00\x00\x00garbage").unwrap();
    assert_bad_input(&grains(&["digest", s(&junk)]), "format-1 friction law");
    std::fs::write(&junk, b"hello").unwrap();
    assert_bad_input(
        &grains(&["resume", s(&junk), "--steps", "1", "--out", out]),
        "foreign",
    );
}

#[test]
fn scene_show_prints_a_spec_that_runs_to_the_same_digest() {
    let d = tmp("show");
    let shown = grains(&["scene", "show", "silo"]);
    assert!(shown.status.success());
    let file = d.join("silo.toml");
    std::fs::write(&file, &shown.stdout).unwrap();
    let a = grains(&[
        "run",
        "--scene",
        "silo",
        "--steps",
        "200",
        "--out",
        s(&d.join("a")),
    ]);
    let b = grains(&[
        "run",
        "--scene",
        s(&file),
        "--steps",
        "200",
        "--out",
        s(&d.join("b")),
    ]);
    assert_eq!(last_digest(&a), last_digest(&b));
    let listed = String::from_utf8(grains(&["scenes"]).stdout).unwrap();
    for name in ["box", "incline", "intruder", "silo"] {
        assert!(
            listed.lines().any(|l| l.starts_with(name)),
            "{name} not listed"
        );
    }
}

#[test]
fn export_then_init_restarts_from_the_same_particles() {
    let d = tmp("export");
    let a = grains(&[
        "run",
        "--scene",
        "incline",
        "--steps",
        "500",
        "--out",
        s(&d.join("a")),
    ]);
    last_digest(&a);
    let csv = d.join("p.csv");
    let e = grains(&["export", s(&d.join("a/state.ckpt")), "--out", s(&csv)]);
    assert!(e.status.success(), "{}", String::from_utf8_lossy(&e.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("id,x,y,vx,vy,omega,radius,fixed\n"));
    assert_eq!(text.lines().count(), 1 + 1500 + 20);
    let b = grains(&[
        "run",
        "--scene",
        "incline",
        "--init",
        s(&csv),
        "--steps",
        "10",
        "--out",
        s(&d.join("b")),
    ]);
    last_digest(&b);
    // Re-exporting the step-0 world gives back the same particles.
    let c = grains(&[
        "run",
        "--scene",
        "incline",
        "--init",
        s(&csv),
        "--steps",
        "0",
        "--out",
        s(&d.join("c")),
    ]);
    last_digest(&c);
    grains(&[
        "export",
        s(&d.join("c/state.ckpt")),
        "--out",
        s(&d.join("q.csv")),
    ]);
    assert_eq!(std::fs::read_to_string(d.join("q.csv")).unwrap(), text);
    // A flowing start is the scene's own preparation's: with a file it is refused, by name.
    let flowing = grains(&[
        "run",
        "--scene",
        "incline",
        "--set",
        "start_speed=10",
        "--init",
        s(&csv),
        "--steps",
        "1",
        "--out",
        s(&d.join("f")),
    ]);
    assert!(!flowing.status.success());
    assert!(
        String::from_utf8_lossy(&flowing.stderr).contains("start_speed"),
        "{}",
        String::from_utf8_lossy(&flowing.stderr)
    );
    // A broken row is refused naming its line.
    let broken = text.replacen(",0.5,1\n", ",-0.5,1\n", 1);
    std::fs::write(&csv, broken).unwrap();
    let run_init = || {
        grains(&[
            "run",
            "--scene",
            "incline",
            "--init",
            s(&csv),
            "--steps",
            "1",
            "--out",
            s(&d.join("x")),
        ])
    };
    assert_bad_input(&run_init(), "radius");
    let overlapping = text.clone() + "9999,1.0,30.0,0,0,0,0.5,0\n9998,1.2,30.0,0,0,0,0.5,0\n";
    std::fs::write(&csv, overlapping).unwrap();
    assert_bad_input(&run_init(), "overlaps");
}

#[test]
fn a_fault_stops_the_run_and_keeps_the_last_good_state() {
    let d = tmp("fault");
    let o = grains(&[
        "run",
        "--scene",
        "box",
        "--set",
        "max_overlap=0.00001",
        "--steps",
        "40000",
        "--out",
        s(&d),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(
        err.contains("run stopped at step") && err.contains("particle") && err.contains("overlap"),
        "{err}"
    );
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["status"], "fault");
    let good_step = manifest["steps"].as_u64().unwrap();
    let dg = grains(&["digest", s(&d.join("state.ckpt"))]);
    assert_eq!(
        String::from_utf8(dg.stdout).unwrap().trim(),
        manifest["digest"].as_str().unwrap()
    );
    // The saved state resumes (and faults again at the same step).
    let r = grains(&[
        "resume",
        s(&d.join("state.ckpt")),
        "--steps",
        "40000",
        "--out",
        s(&d.join("again")),
    ]);
    assert_eq!(r.status.code(), Some(1));
    let again = String::from_utf8(r.stderr).unwrap();
    let step_of = |e: &str| {
        e.split("step ")
            .nth(1)
            .unwrap()
            .split(':')
            .next()
            .unwrap()
            .to_string()
    };
    assert_eq!(step_of(&err), step_of(&again));
    assert!(good_step < step_of(&err).parse::<u64>().unwrap());
}

#[test]
fn averaging_run_resumed_mid_window_gives_the_same_accumulator_bits() {
    let d = tmp("avg");
    let common = [
        "run",
        "--scene",
        "box",
        "--set",
        "n=200",
        "--settle",
        "0.2",
        "--average",
        "0.4",
        "--sample-every",
        "0.05",
    ];
    let (da_dir, db_dir) = (d.join("a"), d.join("b"));
    let mut straight = common.to_vec();
    straight.extend(["--out", s(&da_dir)]);
    let a = grains(&straight);
    let da = last_digest(&a);
    let mut first = common.to_vec();
    // 9000 steps: inside the averaging window, between two snapshots.
    first.extend(["--steps", "9000", "--out", s(&db_dir)]);
    last_digest(&grains(&first));
    let c = grains(&[
        "resume",
        s(&d.join("b/state.ckpt")),
        "--out",
        s(&d.join("c")),
    ]);
    assert_eq!(last_digest(&c), da);
    let (acc_a, acc_c) = (
        std::fs::read(d.join("a/cg.acc")).unwrap(),
        std::fs::read(d.join("c/cg.acc")).unwrap(),
    );
    assert_eq!(
        acc_a, acc_c,
        "accumulator bits differ after a mid-window restart"
    );
    let f = grains(&["fields", s(&d.join("a/cg.acc")), "--out", s(&d.join("f"))]);
    assert!(f.status.success(), "{}", String::from_utf8_lossy(&f.stderr));
    let csv = std::fs::read_to_string(d.join("f/fields.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "x",
        "y",
        "samples",
        "rho",
        "phi",
        "vx",
        "vy",
        "sxx",
        "sxy",
        "syx",
        "syy",
        "p",
        "tau",
        "mu",
        "gamma_dot",
        "inertial",
        "psi",
        "dilation",
        "alpha_deg",
        "u",
        "t_scaled",
        "fluidity",
        "mu_err",
        "phi_err",
    ] {
        assert!(
            header.split(',').any(|h| h == col),
            "fields.csv lacks {col}"
        );
    }
    assert!(std::fs::read_to_string(d.join("f/fields.vti"))
        .unwrap()
        .contains("<ImageData"));
}

fn ensemble(dir: &Path, extra: &[&str]) -> Output {
    let o = ensemble_output(dir, extra);
    assert!(
        o.status.success(),
        "ensemble failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// `grains ensemble` of the test box (4 replicas, settle 0.1, average 0.2) with `extra`.
fn ensemble_output(dir: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "ensemble",
        "--scene",
        "box",
        "--set",
        "n=150",
        "--replicas",
        "4",
        "--settle",
        "0.1",
        "--average",
        "0.2",
        "--sample-every",
        "0.05",
        "--out",
        s(dir),
    ];
    args.extend_from_slice(extra);
    grains(&args)
}

#[test]
fn ensemble_merge_is_byte_identical_for_any_shard_layout_order_and_thread_count() {
    let d = tmp("shards");
    ensemble(&d.join("one"), &["--threads", "1"]);
    let reference = std::fs::read(d.join("one/part-1-of-1.acc")).unwrap();
    ensemble(&d.join("two-threads"), &["--threads", "2"]);
    assert_eq!(
        std::fs::read(d.join("two-threads/part-1-of-1.acc")).unwrap(),
        reference,
        "thread count changed the part"
    );
    for n in [2u32, 4] {
        let mut parts = Vec::new();
        for i in 1..=n {
            let dir = d.join(format!("shards{n}"));
            ensemble(&dir, &["--shard", &format!("{i}/{n}")]);
            parts.push(dir.join(format!("part-{i}-of-{n}.acc")));
        }
        parts.reverse(); // merge in another order than written
        let last = parts.len() - 1;
        parts.swap(0, last);
        let merged = d.join(format!("merged{n}.acc"));
        let mut args = vec!["merge"];
        args.extend(parts.iter().map(|p| s(p)));
        args.extend(["--out", s(&merged)]);
        let o = grains(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(std::fs::read(&merged).unwrap(), reference, "{n} shards");
    }
    // Refusals: overlap, missing, another ensemble.
    let p1 = d.join("shards2/part-1-of-2.acc");
    assert_bad_input(
        &grains(&["merge", s(&p1), s(&p1), "--out", s(&d.join("x.acc"))]),
        "appears in more than one part",
    );
    assert_bad_input(
        &grains(&["merge", s(&p1), "--out", s(&d.join("x.acc"))]),
        "missing replicas 2-3 of 4",
    );
    let o = grains(&[
        "merge",
        s(&p1),
        "--allow-missing",
        "--out",
        s(&d.join("x.acc")),
    ]);
    assert!(
        o.status.success() && String::from_utf8_lossy(&o.stdout).contains("missing replicas 2-3")
    );
    ensemble(&d.join("other"), &["--seed", "99", "--shard", "2/2"]);
    assert_bad_input(
        &grains(&[
            "merge",
            s(&p1),
            s(&d.join("other/part-2-of-2.acc")),
            "--out",
            s(&d.join("x.acc")),
        ]),
        "different ensembles",
    );
}

#[test]
fn an_ensemble_until_steady_records_its_criterion_and_refuses_a_limit_below_settle() {
    let d = tmp("until-steady");
    let steady = [
        "--until-steady",
        "0.6",
        "--steady-window",
        "0.1",
        "--steady-windows",
        "2",
        "--steady-tolerance",
        "0.9",
    ];
    ensemble(&d.join("a"), &steady);
    let plain = d.join("plain");
    ensemble(&plain, &[]);
    // Another settle rule is another run identity.
    assert_bad_input(
        &ensemble_output(&plain, &steady),
        "steady criterion: None there",
    );
    let mut low = steady.to_vec();
    low[1] = "0.05";
    assert_bad_input(
        &ensemble_output(&d.join("b"), &low),
        "invalid --until-steady = 0.05",
    );
    // With a reference no settling box reaches, the criterion alone would pass them (all
    // four above), but no replica is steady; the reference is part of the run's identity.
    let out = String::from_utf8_lossy(&ensemble(&d.join("a"), &steady).stdout).to_string();
    assert!(out.contains("steady           4 of 4"), "{out}");
    let mut far = steady.to_vec();
    far.extend(["--steady-reference", "1000"]);
    assert_bad_input(
        &ensemble_output(&d.join("a"), &far),
        "steady reference: none there, 1000.0 ± 0.0 asked",
    );
    let out = String::from_utf8_lossy(&ensemble(&d.join("far"), &far).stdout).to_string();
    assert!(out.contains("steady           0 of 4"), "{out}");
    assert_bad_input(
        &ensemble_output(&d.join("c"), &["--steady-reference", "1"]),
        "--until-steady",
    );
}

#[test]
fn a_branched_ensemble_is_the_same_bytes_on_any_shard_layout_and_refuses_another_mother() {
    let d = tmp("branched");
    // The mother: the ensemble's box, run on a little.
    let o = grains(&[
        "run",
        "--scene",
        "box",
        "--set",
        "n=150",
        "--steps",
        "2000",
        "--out",
        s(&d.join("mother")),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mother = d.join("mother/state.ckpt");
    let branched = |dir: &Path, extra: &[&str]| {
        let mut args = vec!["--start-from", s(&mother), "--branch-time", "0.1"];
        args.extend_from_slice(extra);
        let mut full = vec![
            "ensemble",
            "--scene",
            "box",
            "--set",
            "n=150",
            "--replicas",
            "4",
            "--average",
            "0.2",
            "--sample-every",
            "0.05",
            "--out",
            s(dir),
        ];
        full.extend(args);
        grains(&full)
    };
    assert!(branched(&d.join("one"), &[]).status.success());
    let reference = std::fs::read(d.join("one/part-1-of-1.acc")).unwrap();
    for i in 1..=2 {
        let o = branched(
            &d.join("two"),
            &["--shard", &format!("{i}/2"), "--threads", "1"],
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let merged = d.join("merged.acc");
    let o = grains(&[
        "merge",
        s(&d.join("two/part-1-of-2.acc")),
        s(&d.join("two/part-2-of-2.acc")),
        "--out",
        s(&merged),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(&merged).unwrap(),
        reference,
        "shards changed the bytes"
    );
    // Branched replicas are not prepared ones: another part, and the same folder is refused.
    ensemble(&d.join("prepared"), &[]);
    assert_ne!(
        std::fs::read(d.join("prepared/part-1-of-1.acc")).unwrap(),
        reference
    );
    assert_bad_input(
        &ensemble_output(&d.join("one"), &[]),
        "start-from: branched from mother",
    );
    // Another kick is another ensemble: its replicas are not resumed as these.
    assert_bad_input(
        &branched(&d.join("one"), &["--branch-kick", "0.02"]),
        "with kick 0.01",
    );
    // The two ensembles compared (a branched one, a prepared one); one against itself is refused.
    let (one, prepared) = (
        d.join("one/part-1-of-1.acc"),
        d.join("prepared/part-1-of-1.acc"),
    );
    let eq_out = d.join("eq");
    let equivalence = |b: &Path, extra: &[&str]| {
        let mut full = vec![
            "study",
            "equivalence",
            "--a",
            s(&one),
            "--b",
            s(b),
            "--out",
            s(&eq_out),
        ];
        full.extend(extra);
        grains(&full)
    };
    let o = equivalence(&prepared, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("equivalent: "));
    let csv = std::fs::read_to_string(d.join("eq/equivalence.csv")).unwrap();
    assert!(csv.starts_with(
        "field,cells,means_agree,errors_agree,errors_agree_brown_forsythe,median_error_ratio,\
         split_p_means,split_p_errors\nphi,"
    ));
    let region = std::fs::read_to_string(d.join("eq/region.csv")).unwrap();
    assert!(
        region.starts_with(
            "field,cells,mean_a,error_a,mean_b,error_b,sigmas,means_p,spread_ratio,spread_p\nphi,"
        ),
        "{region}"
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("region means"));
    // v_x, μ and φ tested within the margin (2 % by default), with the design's MDD.
    let margins = std::fs::read_to_string(d.join("eq/margins.csv")).unwrap();
    let names: Vec<&str> = margins
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').next())
        .collect();
    assert_eq!(names, ["phi", "vx", "mu"], "{margins}");
    assert!(margins.starts_with("field,relative_margin,difference,low,high,verdict,"));
    assert!(margins
        .lines()
        .next()
        .unwrap()
        .ends_with(",replicas_for_margin,replicas_for_equivalence"));
    assert!(margins
        .lines()
        .skip(1)
        .all(|l| l.split(',').nth(1) == Some("0.02")));
    let o = equivalence(&prepared, &["--margin", "2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("a fraction in (0, 1)"));
    assert_bad_input(&equivalence(&one, &[]), "the same ensemble");
    // A mother of another case is refused before anything runs.
    let o = grains(&[
        "ensemble",
        "--scene",
        "box",
        "--set",
        "n=151",
        "--replicas",
        "2",
        "--average",
        "0.2",
        "--start-from",
        s(&mother),
        "--branch-time",
        "0.1",
        "--out",
        s(&d.join("bad")),
    ]);
    assert_bad_input(&o, "of another case than the ensemble");
    // --branch-time needs --start-from, and --settle does not go with it.
    assert!(!grains(&[
        "ensemble",
        "--scene",
        "box",
        "--replicas",
        "2",
        "--average",
        "0.2",
        "--branch-time",
        "1",
        "--out",
        s(&d.join("bad")),
    ])
    .status
    .success());
}

#[test]
fn ensemble_killed_at_random_moments_resumes_to_the_same_bytes() {
    let d = tmp("kill");
    // Replicas from their own preparations, and branched from a mother state.
    let o = grains(&[
        "run",
        "--scene",
        "box",
        "--set",
        "n=300",
        "--steps",
        "3000",
        "--out",
        s(&d.join("mother")),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mother = d.join("mother/state.ckpt");
    for start in [
        vec!["--settle", "0.5"],
        vec!["--start-from", s(&mother), "--branch-time", "0.5"],
    ] {
        killed_ensemble_resumes_to_the_same_bytes(
            &d.join(start[0].trim_start_matches('-')),
            &start,
        );
    }
}

fn killed_ensemble_resumes_to_the_same_bytes(d: &Path, start: &[&str]) {
    let args = |dir: &Path| -> Vec<String> {
        [
            "ensemble",
            "--scene",
            "box",
            "--set",
            "n=300",
            "--replicas",
            "4",
        ]
        .iter()
        .chain(start)
        .chain(&[
            "--average",
            "1.5",
            "--sample-every",
            "0.02",
            "--checkpoint-every",
            "0",
            "--threads",
            "2",
            "--out",
            s(dir),
        ])
        .map(|x| x.to_string())
        .collect()
    };
    let reference_dir = d.join("straight");
    let o = Command::new(env!("CARGO_BIN_EXE_grains"))
        .args(args(&reference_dir))
        .output()
        .unwrap();
    assert!(o.status.success());
    let reference = std::fs::read(reference_dir.join("part-1-of-1.acc")).unwrap();
    let killed = d.join("killed");
    let mut rng = 0x9e3779b97f4a7c15u64;
    let mut kills = 0;
    for _ in 0..4 {
        let mut child = Command::new(env!("CARGO_BIN_EXE_grains"))
            .args(args(&killed))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        std::thread::sleep(std::time::Duration::from_millis(50 + rng % 400));
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap(); // SIGKILL
            kills += 1;
        }
        child.wait().unwrap();
    }
    let o = Command::new(env!("CARGO_BIN_EXE_grains"))
        .args(args(&killed))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        kills > 0,
        "no kill landed mid-run; make the test ensemble longer"
    );
    assert_eq!(
        std::fs::read(killed.join("part-1-of-1.acc")).unwrap(),
        reference,
        "bytes differ after {kills} kills"
    );
    let leftovers: Vec<_> = std::fs::read_dir(killed.join("replicas"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".tmp") || n.ends_with(".ckpt"))
        .collect();
    assert!(leftovers.is_empty(), "left behind: {leftovers:?}");
}

#[test]
fn fit_recovers_the_laws_from_a_fields_file_and_refuses_too_few_points() {
    // `grains fit` follows the reproduction's fit policy (`fit_laws`).
    let d = tmp("fit");
    let mut csv = String::from("x,y,samples,keep,phi,phi_err,mu,mu_err,inertial,inertial_err\n");
    for k in 1..=30 {
        let i = 0.01 * k as f64;
        let mu = 0.25 + (0.65 - 0.25) / (1.0 + 0.3 / i) + if k % 2 == 0 { 0.001 } else { -0.001 };
        let phi = 0.81 - 0.3 * i.powf(0.9) + if k % 3 == 0 { 0.0005 } else { -0.0005 };
        csv.push_str(&format!("0,{k},10,1,{phi},0.001,{mu},0.002,{i},0.001\n"));
    }
    csv.push_str("0,99,10,0,0.1,0.001,9.0,0.002,0.5,0.001\n"); // not kept: must be ignored
                                                               // Kept, on the laws, without errors (a one-block cell): the reproduction's policy keeps it
                                                               // with the median error, so the fit counts 31 points.
    let (i, mu, phi) = (
        0.155f64,
        0.25 + 0.4 / (1.0 + 0.3 / 0.155),
        0.81 - 0.3 * 0.155f64.powf(0.9),
    );
    csv.push_str(&format!("0,98,10,1,{phi},NaN,{mu},NaN,{i},NaN\n"));
    std::fs::write(d.join("fields.csv"), &csv).unwrap();
    let o = grains(&[
        "fit",
        s(&d.join("fields.csv")),
        "--out",
        s(&d.join("fits.json")),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let fits: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("fits.json")).unwrap()).unwrap();
    let check = |model: &str, truth: [f64; 3]| {
        let v = fits[model]["values"].as_array().unwrap();
        let e = fits[model]["errors"].as_array().unwrap();
        for k in 0..3 {
            let (v, e) = (v[k].as_f64().unwrap(), e[k].as_f64().unwrap());
            assert!(
                (v - truth[k]).abs() < 5.0 * e + 1e-6,
                "{model} parameter {k}: {v} ± {e}, truth {}",
                truth[k]
            );
        }
    };
    check("mu_of_i", [0.25, 0.65, 0.3]);
    check("phi_of_i", [0.81, 0.3, 0.9]);
    assert_eq!(
        fits["mu_of_i"]["points"], 31,
        "the error-less kept cell is fitted"
    );
    let few: String = csv.lines().take(4).map(|l| format!("{l}\n")).collect();
    std::fs::write(d.join("few.csv"), few).unwrap();
    assert_bad_input(
        &grains(&["fit", s(&d.join("few.csv")), "--out", s(&d.join("x.json"))]),
        "at least 4",
    );
}

/// fields.vti is read back by VTK itself (python3 with the `vtk` package, Kitware's
/// XMLImageDataReader): the grid's dimensions and the field arrays must be there. Needs
/// `pip install vtk`, so it is `--ignored`:
/// `cargo test --release -p grains-cli fields_vti -- --ignored`.
#[test]
#[ignore]
fn fields_vti_opens_in_vtk() {
    let d = tmp("vti");
    let run = grains(&[
        "run",
        "--scene",
        "silo",
        "--set",
        "n=300",
        "--set",
        "width=30",
        "--set",
        "fill_height=6",
        "--set",
        "orifice=10",
        "--settle",
        "0.1",
        "--average",
        "0.1",
        "--sample-every",
        "0.02",
        "--out",
        s(&d.join("r")),
    ]);
    last_digest(&run);
    let f = grains(&["fields", s(&d.join("r/cg.acc")), "--out", s(&d.join("f"))]);
    assert!(f.status.success(), "{}", String::from_utf8_lossy(&f.stderr));
    let script = r#"
import sys, vtk
r = vtk.vtkXMLImageDataReader()
r.SetFileName(sys.argv[1])
r.Update()
img = r.GetOutput()
cd = img.GetCellData()
names = [cd.GetArrayName(i) for i in range(cd.GetNumberOfArrays())]
print(img.GetDimensions(), img.GetNumberOfCells(), ",".join(names))
"#;
    let o = Command::new("python3")
        .args(["-c", script, s(&d.join("f/fields.vti"))])
        .output()
        .expect("python3 runs");
    assert!(
        o.status.success(),
        "VTK could not read fields.vti: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let out = String::from_utf8(o.stdout).unwrap();
    // Silo grid: 30 columns of w = d, 13 rows (y from -2 to fill_height + 5): 31 x 14 points.
    assert!(out.starts_with("(31, 14, 1) 390 "), "{out}");
    for name in ["keep", "phi", "mu", "mu_err", "psi", "fluidity", "vx", "vy"] {
        assert!(
            out.trim()
                .rsplit(' ')
                .next()
                .unwrap()
                .split(',')
                .any(|n| n == name),
            "{name} missing: {out}"
        );
    }
}

/// The pipelines of both studies (not their numbers): tables and charts are written.
#[test]
fn study_quick_pipelines_write_tables_and_charts() {
    let d = tmp("study");
    let a = grains(&["study", "accuracy", "--quick", "--out", s(&d.join("acc"))]);
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let csv = std::fs::read_to_string(d.join("acc/accuracy.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 5, "{csv}");
    assert!(csv.lines().skip(1).all(|l| l.contains(",ok,")), "{csv}");
    assert!(std::fs::read_to_string(d.join("acc/accuracy.svg"))
        .unwrap()
        .contains("<svg"));
    assert!(std::fs::read(d.join("acc/accuracy.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));
    let st = grains(&["study", "stability", "--quick", "--out", s(&d.join("st"))]);
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let table = std::fs::read_to_string(d.join("st/stability.csv")).unwrap();
    assert_eq!(table.lines().count(), 1 + 4);
    assert!(std::fs::read_to_string(d.join("st/stability.svg"))
        .unwrap()
        .contains("<svg"));
    assert!(std::fs::read(d.join("st/stability.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));
}

/// `study calibrate` on a cut-down scan (2 settings, one angle, 100 time units): its tables,
/// record files and chart; the analysis again from the records alone gives the same table; a
/// γ_t the dt guard refuses is bad input naming gamma_t, before anything runs.
#[test]
fn study_calibrate_writes_its_scan_and_reanalyses_from_the_records() {
    let d = tmp("calibrate");
    let args = |extra: &[&str]| {
        let mut a = vec![
            "study",
            "--threads",
            "2",
            "calibrate",
            "--quick",
            "--gammas",
            "30,300",
            "--angles",
            "19.5",
            "--max-time",
            "100",
            "--window",
            "25",
            "--out",
            s(&d),
        ];
        a.extend_from_slice(extra);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let run = |extra: &[&str]| {
        let a = args(extra);
        grains(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let o = run(&[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "calibrate.csv",
        "calibrate-runs.csv",
        "calibrate.json",
        "calibrate.svg",
        "calibrate.png",
        "runs/g30-t19.5/record.bin",
        "runs/g300-t19.5/windows.csv",
    ] {
        assert!(d.join(f).exists(), "{f}");
    }
    let table = std::fs::read_to_string(d.join("calibrate.csv")).unwrap();
    assert_eq!(table.lines().count(), 1 + 2, "{table}");
    let runs = std::fs::read_to_string(d.join("calibrate-runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 1 + 2, "{runs}");
    let again = run(&["--analyse-only"]);
    assert!(again.status.success());
    assert_eq!(
        std::fs::read_to_string(d.join("calibrate.csv")).unwrap(),
        table
    );
    assert_bad_input(
        &grains(&[
            "study",
            "calibrate",
            "--quick",
            "--gammas",
            "5000",
            "--out",
            s(&d.join("x")),
        ]),
        "gamma_t",
    );
}

#[test]
fn render_draws_every_disk_as_svg_and_png() {
    let d = tmp("render");
    last_digest(&grains(&[
        "run",
        "--scene",
        "intruder",
        "--set",
        "n=200",
        "--steps",
        "100",
        "--out",
        s(&d.join("r")),
    ]));
    let out = d.join("snap.svg");
    let o = grains(&["render", s(&d.join("r/state.ckpt")), "--out", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(&out).unwrap();
    // 200 grains + 20 base disks + the intruder + the gravity arrow head.
    assert_eq!(svg.matches("<circle").count(), 200 + 20 + 1 + 1);
    // The same drawing as PNG (text from the embedded font).
    let png = d.join("snap.png");
    let o = grains(&["render", s(&d.join("r/state.ckpt")), "--out", s(&png)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
    assert_bad_input(
        &grains(&[
            "render",
            s(&d.join("r/state.ckpt")),
            "--out",
            s(&d.join("x.gif")),
        ]),
        ".svg or .png",
    );
}

#[test]
fn run_with_frames_writes_one_png_per_interval() {
    let d = tmp("frames");
    let o = grains(&[
        "run",
        "--scene",
        "box",
        "--set",
        "n=100",
        "--time",
        "0.45",
        "--frames",
        "0.1",
        "--out",
        s(&d),
    ]);
    last_digest(&o);
    let mut frames: Vec<String> = std::fs::read_dir(d.join("frames"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|f| f != "view.json")
        .collect();
    frames.sort();
    assert_eq!(frames.len(), 4, "{frames:?}");
    assert!(frames
        .iter()
        .all(|f| f.starts_with("frame-") && f.ends_with(".png")));
    assert_bad_input(
        &grains(&[
            "run",
            "--scene",
            "box",
            "--time",
            "0.1",
            "--frames=-1",
            "--out",
            s(&d),
        ]),
        "--frames",
    );
}

/// A small soft incline that becomes steady within a few time units, and a loose criterion
/// for it (the until-steady tests share both).
const SMALL_INCLINE: [&str; 9] = [
    "run",
    "--numerics",
    "soft",
    "--scene",
    "incline",
    "--set",
    "n=300",
    "--set",
    "length=10",
];
const LOOSE_WATCH: [&str; 7] = [
    "--until-steady",
    "--steady-window",
    "1",
    "--steady-windows",
    "3",
    "--steady-tolerance",
    "0.5",
];

#[test]
fn until_steady_resumed_mid_window_stops_at_the_same_step() {
    let d = tmp("steady");
    let watch = LOOSE_WATCH;
    let run = |time: &str, out: &Path| {
        let mut args: Vec<&str> = SMALL_INCLINE.to_vec();
        args.extend(watch);
        args.extend(["--time", time, "--out", s(out)]);
        grains(&args)
    };
    let whole = last_digest(&run("20", &d.join("a")));
    // Stopped after 1.5 time units, before the criterion can hold: exit 1, state written with
    // the detector's windows so far; resuming continues them.
    let o = run("1.5", &d.join("b"));
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("did not become steady"));
    let (ckpt, out) = (d.join("b/state.ckpt"), d.join("c"));
    let mut args = vec!["resume", s(&ckpt)];
    args.extend(watch);
    args.extend(["--time", "18.5", "--out", s(&out)]);
    assert_eq!(last_digest(&grains(&args)), whole);
}

/// `bench --from` changes only what leaves the restored state valid (the skin, the force-path
/// choice) and refuses, in one line naming the allowed keys, anything else.
#[test]
fn bench_from_a_checkpoint_takes_only_the_settings_a_restored_state_allows() {
    let state = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../golden/steady/incline19.ckpt"
    );
    assert_bad_input(
        &grains(&[
            "bench", "--from", state, "--set", "theta=20", "--steps", "5",
        ]),
        "allowed there: skin, parallel_threshold, parallel_min_threads",
    );
    assert_bad_input(
        &grains(&[
            "bench",
            "--numerics",
            "soft",
            "--from",
            state,
            "--steps",
            "5",
        ]),
        "--numerics",
    );
    let listed = |extra: &[&str]| -> f64 {
        let mut args = vec!["bench", "--threads", "1", "--from", state, "--steps", "5"];
        args.extend_from_slice(extra);
        let o = grains(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let out = String::from_utf8(o.stdout).unwrap();
        let line = out.lines().find(|l| l.starts_with("listed pairs")).unwrap();
        line.split_whitespace().nth(2).unwrap().parse().unwrap()
    };
    let stored = listed(&[]);
    let narrower = listed(&["--set", "skin=0.1"]);
    let wider = listed(&["--set", "skin=0.8"]);
    assert!(
        narrower < stored - 0.3 && wider > stored + 0.3,
        "skin 0.1 / stored 0.4 / 0.8 list {narrower} / {stored} / {wider} pairs per grain"
    );
}

/// `study decorrelation` on a shipped steady silo for 3 time units: one CSV row per 0.1 time
/// unit from the start, the height correlation 1 at the start and below 1 after, and the
/// summary's times, marked not converged; too short a run is bad input naming --time.
#[test]
fn study_decorrelation_records_the_series_and_its_times() {
    let d = tmp("decorrelation");
    let state = Path::new(env!("CARGO_MANIFEST_DIR")).join("../golden/steady/quick/silo-20.ckpt");
    let out = d.join("dec");
    let o = grains(&[
        "study",
        "--threads",
        "1",
        "decorrelation",
        "--from",
        s(&state),
        "--time",
        "3",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("decorrelation.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert!((30..=32).contains(&rows.len()), "{} rows", rows.len());
    assert_eq!(rows[0][3], 1.0);
    assert!(rows.last().unwrap()[3] < 1.0);
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("decorrelation.json")).unwrap()).unwrap();
    assert!(json["integrated_time_mean_vx"].as_f64().unwrap() > 0.0);
    // 31 samples are too few for a blocking curve: nothing shows a plateau, so the run is
    // not converged, offers no branch time and says so.
    assert_eq!(json["converged"], serde_json::Value::Bool(false));
    assert!(json["branch_time_3x"].is_null());
    assert!(String::from_utf8_lossy(&o.stdout).contains("NOT CONVERGED"));
    let short = grains(&[
        "study",
        "decorrelation",
        "--from",
        s(&state),
        "--time",
        "1",
        "--out",
        s(&out),
    ]);
    assert_eq!(short.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&short.stderr).contains("--time"));
}

/// `--steady-reference`: a reference the flow agrees with stops the run where the window
/// criterion alone does; one it cannot reach keeps it settling, the checkpoint carries it, and
/// a resumed run keeps it (another one given there is refused).
#[test]
fn a_steady_reference_holds_the_run_until_it_agrees_and_travels_in_the_checkpoint() {
    let d = tmp("steady-reference");
    let run = |extra: &[&str], out: &Path| {
        let mut args: Vec<&str> = SMALL_INCLINE.to_vec();
        args.extend(LOOSE_WATCH);
        args.extend(["--time", "20", "--out", s(out)]);
        args.extend_from_slice(extra);
        grains(&args)
    };
    let plain = run(&[], &d.join("plain"));
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("plain/manifest.json")).unwrap())
            .unwrap();
    let speeds: Vec<f64> = manifest["steady"]["last_window_mean_speeds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let mean = speeds.iter().sum::<f64>() / speeds.len() as f64;
    let agreeing = run(
        &["--steady-reference", &mean.to_string()],
        &d.join("agreeing"),
    );
    assert_eq!(last_digest(&agreeing), last_digest(&plain));
    assert!(String::from_utf8_lossy(&agreeing.stderr).contains("0.00 % from the reference"));
    // The plain run's end state, resumed with that reference, tests the window it stopped on
    // and stops there, as the run with the reference from the start did.
    let (plain_ckpt, plain_resumed, reference) = (
        d.join("plain/state.ckpt"),
        d.join("plain-resumed"),
        mean.to_string(),
    );
    let mut args = vec!["resume", s(&plain_ckpt)];
    args.extend(LOOSE_WATCH);
    args.extend(["--steady-reference", &reference, "--time", "5"]);
    args.extend(["--out", s(&plain_resumed)]);
    assert_eq!(last_digest(&grains(&args)), last_digest(&plain));
    let far = (10.0 * mean).to_string();
    let o = run(&["--steady-reference", &far], &d.join("far"));
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("from the reference, 50.00 % allowed"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let (ckpt, resumed) = (d.join("far/state.ckpt"), d.join("resumed"));
    let resume = |extra: &[&str]| {
        let mut args = vec!["resume", s(&ckpt)];
        args.extend(LOOSE_WATCH);
        args.extend(["--time", "10", "--out", s(&resumed)]);
        args.extend_from_slice(extra);
        grains(&args)
    };
    assert_bad_input(
        &resume(&["--steady-reference", "1"]),
        "differs from the checkpoint's",
    );
    let o = resume(&[]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "the carried reference still binds"
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("from the reference"));
    assert_bad_input(
        &run(&["--steady-reference=-1"], &d.join("negative")),
        "steady_reference",
    );
}

/// `grains scenes | head -0`: a closed standard output ends grains as it ends any filter (by
/// SIGPIPE), with nothing on stderr, not a panic's backtrace.
#[test]
fn a_closed_output_ends_the_program_quietly() {
    use std::os::unix::process::ExitStatusExt;
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    let o = Command::new(env!("CARGO_BIN_EXE_grains"))
        .arg("scenes")
        .stdout(writer)
        .output()
        .expect("grains runs");
    assert_eq!(o.status.signal(), Some(13), "{o:?}");
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
