//! `grains reproduce` on the tiny profile (seconds): the files, the figure count, the fit
//! plumbing, bit-identical reruns, and that the report's numbers come from the data (change
//! the data, the report changes with it). Also: the quick profile's shipped steady
//! checkpoints match their compiled-in digests, and a tampered one is refused before any run.

use grains::cg::accumulator::Sum;
use grains::cg::Accumulator;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn grains(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_grains"))
        .args(args)
        .output()
        .expect("grains runs")
}

fn ok(o: Output) -> String {
    assert!(
        o.status.success(),
        "failed: {}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("grains-repro-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `grains reproduce --profile tiny --out DIR EXTRA...`
fn tiny(dir: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["reproduce", "--profile", "tiny", "--out", s(dir)];
    args.extend_from_slice(extra);
    grains(&args)
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

const FIGURES: [&str; 14] = [
    "fig1a-incline-19.5",
    "fig1b-intruder-19.5",
    "fig1c-silo-8",
    "fig2a-silo-8",
    "fig2b-intruder-19.5",
    "figS1a-silo-8",
    "figS1b-intruder-19.5",
    "figS2a-silo-8",
    "figS2b-intruder-19.5",
    "fig3a-mu-I",
    "fig3b-phi-I",
    "fig4-fluidity",
    "beverloo",
    "incline-profiles",
];

#[test]
fn tiny_profile_writes_every_output_and_the_report_follows_the_data() {
    let dir = tmp("tiny");
    let out = ok(tiny(&dir, &["--threads", "2"]));
    assert!(
        out.contains("estimated cost"),
        "the plan and its cost come first: {out}"
    );
    for f in ["report.md", "report.html", "fits.json", "manifest.json"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    for case in ["incline-19.5", "intruder-19.5", "silo-8"] {
        for f in ["fields.csv", "fields.vti"] {
            assert!(
                dir.join("fields").join(case).join(f).is_file(),
                "{case}/{f}"
            );
        }
    }
    let figures: Vec<String> = std::fs::read_dir(dir.join("figures"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(figures.len(), 2 * FIGURES.len(), "{figures:?}");
    for f in FIGURES {
        for ext in ["svg", "png"] {
            let p = dir.join("figures").join(format!("{f}.{ext}"));
            let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            assert!(bytes.len() > 1000, "{} is nearly empty", p.display());
            if ext == "png" {
                assert_eq!(&bytes[1..4], b"PNG");
            }
        }
        let svg = read(&dir.join("figures").join(format!("{f}.svg")));
        assert!(
            svg.contains("TINY"),
            "{f} does not say which profile made it"
        );
    }
    let report = read(&dir.join("report.md"));
    let html = read(&dir.join("report.html"));
    for f in FIGURES {
        assert!(
            report.contains(&format!("figures/{f}.png")),
            "report.md lacks {f}"
        );
    }
    assert_eq!(
        html.matches("<svg").count(),
        FIGURES.len(),
        "every figure inline in the html"
    );
    // Every case says where its errors come from (the tiny profile: 2 replicas each) and its
    // between-replica share of u²; with no ensemble shipped the verdict table says so.
    let errors = report
        .split("## Where the errors come from")
        .nth(1)
        .and_then(|t| t.split("\n## ").next())
        .expect("the errors section");
    for case in ["incline-19.5", "intruder-19.5", "silo-8"] {
        let row = errors
            .lines()
            .find(|l| l.starts_with(&format!("| {case} |")))
            .unwrap_or_else(|| panic!("{case} not in the split table: {errors}"));
        assert!(row.contains("| 2 replicas of "), "{row}");
    }
    assert!(
        report.contains("No ensemble shipped"),
        "the verdict table's absence said"
    );
    let fits: serde_json::Value = serde_json::from_str(&read(&dir.join("fits.json"))).unwrap();
    // Fig. 4 draws every kept cell once in each panel: a caption that counts the points
    // beyond the axes counts them out of all of them.
    let cells: u64 = fits["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["kept_cells"].as_u64().unwrap())
        .sum();
    let fig4 = report
        .split("*Fig. 4:")
        .nth(1)
        .and_then(|t| t.split('*').next())
        .expect("Fig. 4's caption");
    assert!(
        fig4.contains(&format!(
            " of {cells} points lie beyond the axes and are drawn as triangles on the edge"
        )),
        "{fig4}"
    );
    // Fit plumbing: every geometry and the pooled data, both laws, a value or a stated error.
    // Every case states its time blocks' trend; the tiny profile's 2 blocks are too few to
    // test one (null), as an ensemble's replicas are (not in time order).
    for c in fits["cases"].as_array().unwrap() {
        assert!(
            c.as_object().unwrap().contains_key("time_block_drift")
                && (c["time_block_drift"].is_null()
                    || c["time_block_drift"]["blocks"].as_u64().unwrap() >= 4),
            "{c}"
        );
    }
    let geometries = fits["geometries"].as_array().unwrap();
    let names: Vec<&str> = geometries
        .iter()
        .map(|g| g["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["incline", "intruder", "silo", "all"]);
    for g in geometries {
        for law in ["mu_of_i", "phi_of_i"] {
            let f = &g[law];
            assert!(
                f["values"].as_array().is_some_and(|v| v.len() == 3) || f["error"].is_string(),
                "{law}: {f}"
            );
        }
    }
    let claims = fits["claims"].as_array().unwrap();
    assert!(claims.len() >= 11, "{} claims", claims.len());
    for c in claims {
        let verdict = c["verdict"].as_str().unwrap();
        assert!(
            ["agrees", "disagrees", "cannot decide", "calibrated"].contains(&verdict),
            "{verdict}"
        );
        assert!(!c["criterion"].as_str().unwrap().is_empty());
    }
    // The silo's kept cells all lie the boundary distance (tiny profile: 1 d) above the base
    // line, over the orifice too.
    let silo = read(&dir.join("fields/silo-8/fields.csv"));
    let head: Vec<&str> = silo.lines().next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (y, keep) = (col("y"), col("keep"));
    let kept: Vec<f64> = silo
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|r| r[keep] == "1")
        .map(|r| r[y].parse().unwrap())
        .collect();
    assert!(
        !kept.is_empty() && kept.iter().all(|&y| y >= 1.0),
        "{kept:?}"
    );
    for c in claims {
        // (report.md escapes the `|` of |ε| inside its table cells)
        let evidence = c["evidence"].as_str().unwrap().replace('|', "\\|");
        assert!(
            report.contains(&evidence),
            "claim evidence in the report: {evidence}"
        );
    }

    // The same command again (finished runs are kept) analyses to the same bytes.
    let before = read(&dir.join("fits.json"));
    ok(tiny(&dir, &[]));
    assert_eq!(read(&dir.join("fits.json")), before);

    // Change the data: raise the incline's contact shear stress by half in every replica.
    let part = dir.join("cases/incline-19.5/part-1-of-1.acc");
    let mut acc = Accumulator::decode(&std::fs::read(&part).unwrap()).unwrap();
    let cells = acc.header.grid.cells();
    for b in &mut acc.blocks {
        for c in 0..cells {
            for k in [Sum::FrXY as usize, Sum::FrYX as usize] {
                b.sums[c * grains::cg::accumulator::SUMS + k] *= 1.5;
            }
        }
    }
    std::fs::write(&part, acc.encode()).unwrap();
    ok(tiny(&dir, &["--analyse-only"]));
    let after: serde_json::Value = serde_json::from_str(&read(&dir.join("fits.json"))).unwrap();
    let mu = |v: &serde_json::Value| v["cases"][0]["mu"]["value"].as_f64().unwrap();
    assert_eq!(after["cases"][0]["case"], "incline-19.5");
    assert!((mu(&after) - mu(&fits)).abs() > 1e-3, "μ follows the data");
    let new_report = read(&dir.join("report.md"));
    assert_ne!(new_report, report);
    assert!(
        new_report.contains(&format!("{:.4}", mu(&after))),
        "the report prints the new bulk μ {:.4}",
        mu(&after)
    );

    // fields/NAME holds what the analysis used: with one replica marked not steady, the
    // incline's fields come from the other replica alone (half the samples), and its kept
    // cells are the cells the analysis kept (every block was re-derived before).
    let samples_of = |dir: &Path| -> Vec<u64> {
        read(&dir.join("fields/incline-19.5/fields.csv"))
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
            .collect()
    };
    let all_blocks = samples_of(&dir);
    let mut acc = Accumulator::decode(&std::fs::read(&part).unwrap()).unwrap();
    let one_block = acc.blocks[1].samples;
    acc.blocks[1].steady = Some(false);
    std::fs::write(&part, acc.encode()).unwrap();
    ok(tiny(&dir, &["--analyse-only"]));
    let steady_only = samples_of(&dir);
    assert!(all_blocks.iter().all(|&n| n == steady_only[0] + one_block));
    assert!(
        steady_only.iter().all(|&n| n == acc.blocks[0].samples),
        "{steady_only:?}"
    );
    // A case with a replica that is not steady keeps no cell (the analysis excludes it), and
    // its fields.csv says so.
    let fits: serde_json::Value = serde_json::from_str(&read(&dir.join("fits.json"))).unwrap();
    assert_eq!(fits["cases"][0]["kept_cells"], 0);
    let incline = read(&dir.join("fields/incline-19.5/fields.csv"));
    assert!(incline
        .lines()
        .skip(1)
        .all(|l| l.split(',').nth(3) == Some("0")));
    let _ = std::fs::remove_dir_all(&dir);
}

fn shipped() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../golden/steady/quick")
}

#[test]
fn shipped_steady_checkpoints_match_their_digests() {
    let manifest: toml::Table = toml::from_str(&read(&shipped().join("manifest.toml"))).unwrap();
    let entries = manifest["checkpoint"].as_array().expect("entries");
    assert_eq!(entries.len(), 15, "every quick case has a steady start");
    for e in entries {
        let file = shipped().join(e["file"].as_str().unwrap());
        let out = ok(grains(&["digest", s(&file)]));
        assert_eq!(
            out.trim().trim_start_matches("digest "),
            e["digest"].as_str().unwrap(),
            "{}",
            file.display()
        );
    }
}

#[test]
fn a_tampered_steady_checkpoint_is_refused_before_any_run() {
    let dir = tmp("tampered");
    let steady = dir.join("steady");
    std::fs::create_dir_all(&steady).unwrap();
    for e in std::fs::read_dir(shipped()).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, steady.join(p.file_name().unwrap())).unwrap();
    }
    // Replace one case's state by another's: a valid checkpoint, the wrong digest.
    std::fs::copy(
        steady.join("incline-18.5.ckpt"),
        steady.join("incline-19.5.ckpt"),
    )
    .unwrap();
    let o = grains(&[
        "reproduce",
        "--profile",
        "quick",
        "--steady-dir",
        s(&steady),
        "--out",
        s(&dir.join("out")),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("incline-19.5.ckpt") && err.contains("digest"),
        "{err}"
    );
    assert!(
        !dir.join("out/cases/incline-14.5/state.ckpt").exists(),
        "nothing ran"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sharded_tiny_profile_merges_to_the_same_fits_as_one_run_even_with_an_empty_shard() {
    let whole = tmp("whole");
    ok(tiny(&whole, &[]));
    let sharded = tmp("sharded");
    // Three shards of two replicas: the first holds none and must simply do nothing.
    for shard in ["1/3", "2/3", "3/3"] {
        let out = ok(tiny(&sharded, &["--shard", shard]));
        assert!(
            !sharded.join("fits.json").exists() || shard == "3/3",
            "{out}"
        );
    }
    // Both shards' parts are in DIR: the plain command merges and analyses without running.
    let o = tiny(&sharded, &[]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    ok(o);
    assert!(err.contains("replicas finished before, kept"), "{err}");
    assert_eq!(
        read(&sharded.join("fits.json")),
        read(&whole.join("fits.json"))
    );
    let _ = std::fs::remove_dir_all(&whole);
    let _ = std::fs::remove_dir_all(&sharded);
}

fn shipped_ensemble() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../golden/ensemble")
}

/// The shipped ensemble's one replica that CI rebuilds: its manifest's `rebuild` command, run
/// as recorded (OUT a fresh folder), makes that replica's block with the bytes of the shipped
/// part's block (under the part's header), and every shipped part has its manifest's digest.
/// While golden/ensemble holds the tiny profile's stand-in (`stand_in = true`) this rebuilds a
/// tiny replica in seconds; the ensemble profile's parts, once shipped, go through the same test.
#[test]
fn one_shipped_ensemble_replica_rebuilds_to_the_shipped_bytes() {
    let manifest: toml::Table =
        toml::from_str(&read(&shipped_ensemble().join("manifest.toml"))).unwrap();
    for p in manifest["part"].as_array().unwrap() {
        let bytes = std::fs::read(shipped_ensemble().join(p["file"].as_str().unwrap())).unwrap();
        assert_eq!(
            blake3::hash(&bytes).to_hex().to_string(),
            p["blake3"].as_str().unwrap(),
            "{p}"
        );
    }
    let rebuild = &manifest["rebuild"];
    let (case, k) = (
        rebuild["case"].as_str().unwrap(),
        rebuild["replica"].as_integer().unwrap() as u64,
    );
    let dir = tmp("rebuild");
    let command = rebuild["command"].as_str().unwrap();
    let words: Vec<&str> = command
        .split_whitespace()
        .map(|w| if w == "OUT" { s(&dir) } else { w })
        .collect();
    assert_eq!(words[0], "grains", "{command}");
    let out = ok(grains(&words[1..]));
    assert!(out.contains("nothing analysed"), "{out}");
    let rebuilt = std::fs::read(
        dir.join("cases")
            .join(case)
            .join("replicas")
            .join(format!("r{k:06}.acc")),
    )
    .unwrap();
    let part = Accumulator::decode(
        &std::fs::read(shipped_ensemble().join(format!("{case}.acc"))).unwrap(),
    )
    .unwrap();
    let block = part.blocks.iter().find(|b| b.index == k).unwrap().clone();
    let shipped_block = Accumulator {
        header: part.header.clone(),
        blocks: vec![block],
    };
    assert!(
        rebuilt == shipped_block.encode(),
        "replica {k} of {case} rebuilt by `{command}` differs from the shipped block"
    );
    // Only that replica ran.
    let ran: Vec<_> = std::fs::read_dir(dir.join("cases").join(case).join("replicas"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".acc"))
        .collect();
    assert_eq!(ran, [format!("r{k:06}.acc")]);
    let _ = std::fs::remove_dir_all(&dir);
}
