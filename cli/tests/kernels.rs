//! Coarse-graining kernels on the command line: accumulators of the formats before kernels
//! (3 to 5, shipped under golden/formats/) read as the box at spacing = w and give the very
//! fields bytes the build before kernels wrote; `--kernel`, `--cg-width` and `--spacing` on
//! `grains run` and `grains fields` (an accumulator's must match its sums; a checkpoint's
//! snapshot is coarse-grained with them), the kernel recorded in the output, and every bad
//! value refused in one line naming the option and its range.

mod common;
use common::*;
use std::path::{Path, PathBuf};

fn golden(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../golden/formats")
        .join(file)
}

fn digest(p: &Path) -> String {
    blake3::hash(&std::fs::read(p).unwrap())
        .to_hex()
        .to_string()
}

/// blake3 of fields.csv and fields.vti of `grains fields` on each fixture, as the build before
/// kernels wrote them (compared byte for byte with its output when kernels came): the box at
/// spacing = w keeps its bytes. accumulator-v5.acc is a 2-block average of a small intruder
/// (`grains run --threads 1 --scene intruder --numerics soft --set n=400 --set length=20
/// --time 3 --settle 1 --average 2 --sample-every 0.1 --time-blocks 2`, format 5).
const BEFORE_KERNELS: [(&str, &str, &str); 3] = [
    (
        "accumulator-v3.acc",
        "c48ee6476a256ffd06ad5a673d26776ac5a5b525d0fd6d54e1d797bb24e3a747",
        "8dfaa1f97120a5d9a4bb477be18176619cd49ab960e6def9ca0751dae614652a",
    ),
    (
        "accumulator-v4.acc",
        "d96e6b231bfba7b7ae08509d89d130569b5a1d206b3ecdac9b57b4f5e72b3af9",
        "20fc9a32b7e76ee54122022ec6d75397ca401d3fd6e3a8ba207bfead6bca218e",
    ),
    (
        "accumulator-v5.acc",
        "8f64c5d576d8f8f056907321ff154537345200056b7436c4d317b0ac390517d0",
        "00a20542c0fe4673bdf2c8a0347a7f92115c76b87a4e75056032d10291f11842",
    ),
];

#[test]
fn accumulators_before_kernels_read_as_the_box_and_give_the_same_fields_bytes() {
    let d = tmp("kernels", "old-formats");
    let mut got = Vec::new();
    for (file, _, _) in BEFORE_KERNELS {
        let out = d.join(file);
        ok(&grains(&["fields", s(&golden(file)), "--out", s(&out)]));
        got.push((
            file,
            digest(&out.join("fields.csv")),
            digest(&out.join("fields.vti")),
        ));
        // Asking for what it holds is fine; anything else is refused, naming the option.
        ok(&grains(&[
            "fields",
            s(&golden(file)),
            "--kernel",
            "box",
            "--out",
            s(&d.join("again")),
        ]));
        let e = refused(
            &[
                "fields",
                s(&golden(file)),
                "--kernel",
                "lucy",
                "--out",
                s(&d.join("no")),
            ],
            "another kernel than the sums'",
        );
        assert!(
            e.contains("--kernel lucy asked") && e.contains("box"),
            "{e}"
        );
    }
    let got: Vec<(&str, &str, &str)> = got
        .iter()
        .map(|(f, c, v)| (*f, c.as_str(), v.as_str()))
        .collect();
    assert_eq!(got, BEFORE_KERNELS);
}

/// A short averaging run per kernel on a layer: its accumulator says which kernel, its fields
/// say it too (a first `#` line and a VTI FieldData), the box at spacing = w says nothing (its
/// files are as they were), and `grains fields` of its checkpoint coarse-grains the snapshot.
#[test]
fn runs_record_their_kernel_and_fields_of_a_checkpoint_use_the_asked_one() {
    let d = tmp("kernels", "runs");
    for (kernel, spacing) in [
        ("box", "1"),
        ("box", "0.5"),
        ("gaussian", "0.5"),
        ("lucy", "0.25"),
    ] {
        let run = d.join(format!("{kernel}-{spacing}"));
        ok(&grains(&[
            "run",
            "--threads",
            "1",
            "--scene",
            "box",
            "--set",
            "n=60",
            "--time",
            "0.5",
            "--average",
            "0.3",
            "--time-blocks",
            "2",
            "--kernel",
            kernel,
            "--spacing",
            spacing,
            "--out",
            s(&run),
        ]));
        let acc =
            grains::cg::Accumulator::decode(&std::fs::read(run.join("cg.acc")).unwrap()).unwrap();
        assert_eq!(acc.header.kernel.shape.name(), kernel);
        assert_eq!(acc.header.grid.dy, spacing.parse::<f64>().unwrap());
        let fields = run.join("fields");
        ok(&grains(&[
            "fields",
            s(&run.join("cg.acc")),
            "--out",
            s(&fields),
        ]));
        let csv = std::fs::read_to_string(fields.join("fields.csv")).unwrap();
        let vti = std::fs::read_to_string(fields.join("fields.vti")).unwrap();
        let default = kernel == "box" && spacing == "1";
        let note = format!(
            "# kernel={kernel} cg_width=1.0 spacing={:?}",
            spacing.parse::<f64>().unwrap()
        );
        if default {
            assert!(csv.starts_with("x,y,samples,keep,"), "{}", &csv[..60]);
            assert!(!vti.contains("FieldData"));
        } else {
            assert_eq!(csv.lines().next().unwrap(), note);
            assert_eq!(csv.lines().nth(1), Some(csv_columns(&csv)));
            assert!(vti.contains(r#"Name="coarse_graining""#));
        }
        let snapshot = run.join("snapshot");
        ok(&grains(&[
            "fields",
            s(&run.join("state.ckpt")),
            "--kernel",
            kernel,
            "--spacing",
            spacing,
            "--out",
            s(&snapshot),
        ]));
        let one = std::fs::read_to_string(snapshot.join("fields.csv")).unwrap();
        assert_eq!(one.lines().next() == Some(note.as_str()), !default);
    }
}

/// The column line of a fields.csv (after its note, if any).
fn csv_columns(csv: &str) -> &str {
    csv.lines().find(|l| !l.starts_with('#')).unwrap()
}

#[test]
fn bad_kernel_settings_are_refused_in_one_line_naming_the_option() {
    let d = tmp("kernels", "refusals");
    let run = d.join("r");
    ok(&grains(&[
        "run",
        "--threads",
        "1",
        "--scene",
        "box",
        "--set",
        "n=40",
        "--steps",
        "10",
        "--out",
        s(&run),
    ]));
    let ckpt = run.join("state.ckpt");
    let out = d.join("f");
    let fields = |extra: &[&str]| {
        let mut a = vec!["fields", s(&ckpt), "--out", s(&out)];
        a.extend_from_slice(extra);
        refused(&a, &format!("{extra:?}"))
    };
    for (extra, names) in [
        (&["--spacing", "0"][..], "0 is not allowed"),
        (&["--spacing=-1"][..], "is not allowed"),
        (&["--kernel", "cubic"][..], "box, gaussian or lucy"),
        (&["--kernel", "gaussian", "--spacing", "2"][..], "spacing"),
        (
            &["--kernel", "lucy", "--spacing", "0.1"][..],
            "0.25 <= spacing <= w",
        ),
        (&["--kernel", "box", "--spacing", "0.4"][..], "whole k"),
        (&["--kernel", "gaussian", "--cg-width", "9"][..], "cg_width"),
    ] {
        let e = fields(extra);
        assert!(e.contains(names), "{extra:?}: {e}");
    }
    // The silo's side walls: only the box at spacing = w.
    let e = refused(
        &[
            "run",
            "--scene",
            "silo",
            "--steps",
            "10",
            "--average",
            "1",
            "--kernel",
            "gaussian",
            "--out",
            s(&d.join("silo")),
        ],
        "a smooth kernel in the silo",
    );
    assert!(e.contains("kernel") && e.contains("silo"), "{e}");
}

/// A checkpoint written mid-average by the build before kernels (its averaging state holds a
/// format-5 header: `grains run --threads 1 --scene box --set n=60 --time 0.3 --settle 0.1
/// --average 0.5 --sample-every 0.05 --time-blocks 2`) resumes as the box at spacing = w, to
/// the state digest that build reached from it (d948aeed…, `grains resume … --time 0.4`).
#[test]
fn a_checkpoint_averaging_before_kernels_resumes_as_the_box() {
    let d = tmp("kernels", "old-checkpoint");
    let out = d.join("resumed");
    let text = ok(&grains(&[
        "resume",
        s(&golden("averaging-before-kernels.ckpt")),
        "--time",
        "0.4",
        "--out",
        s(&out),
    ]));
    assert!(
        text.contains("d948aeedc8ce8be16c89a1f334b3a1a145b82c6e631de5631ccc9764a2536816"),
        "{text}"
    );
    let acc = grains::cg::Accumulator::decode(&std::fs::read(out.join("cg.acc")).unwrap()).unwrap();
    assert_eq!(acc.header.kernel, grains::cg::kernel::Kernel::box_of(1.0));
    // Snapshots at 0.1, 0.15, …, 0.6: the samples that build's own resume holds too.
    assert_eq!(acc.blocks.iter().map(|b| b.samples).sum::<u64>(), 11);
}
