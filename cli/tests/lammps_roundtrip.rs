//! LAMMPS reads what grains writes, and grains reads it back: a `--dump-format lammps` dump
//! through LAMMPS's `read_dump`, an exported data file through `read_data`, each written back
//! by LAMMPS's `write_dump` at 17 significant digits and compared with grains' values; the
//! exported data file starts the same grains run as the exported CSV, in either density
//! convention. The LAMMPS tests need the `lmp` executable (`pip install lammps mpich`: the
//! wheel's `lmp`); without it they print "skipped: lmp not found" and pass.

mod common;
use common::{grains, ok, s, tmp};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The LAMMPS executable: `lmp` on PATH, else in python3's scripts folder (where pip puts it).
fn lmp() -> Option<PathBuf> {
    let scripts = Command::new("python3")
        .args([
            "-c",
            "import sysconfig; print(sysconfig.get_path('scripts'))",
        ])
        .output()
        .ok()
        .map(|o| PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()).join("lmp"));
    let runs = |exe: &Path| {
        Command::new(exe)
            .args(["-in", "/dev/null", "-log", "none", "-screen", "none"])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    std::iter::once(PathBuf::from("lmp"))
        .chain(scripts)
        .find(|exe| runs(exe))
}

/// `lmp()`, or None after saying on stderr that the test is skipped.
fn lmp_or_skip() -> Option<PathBuf> {
    let exe = lmp();
    if exe.is_none() {
        eprintln!("skipped: lmp not found (pip install lammps mpich)");
    }
    exe
}

/// `grains export CKPT --format FORMAT --out OUT`, which must succeed.
fn export(ckpt: &Path, format: &str, out: &Path) {
    ok(&grains(&[
        "export",
        s(ckpt),
        "--format",
        format,
        "--out",
        s(out),
    ]));
}

/// Runs a LAMMPS input script (`script`, with `vars` as `-var NAME VALUE`) in `dir`.
fn run_lammps(exe: &Path, dir: &Path, script: &str, vars: &[(&str, &str)]) {
    let input = dir.join("in.lammps");
    std::fs::write(&input, script).unwrap();
    let mut cmd = Command::new(exe);
    cmd.current_dir(dir)
        .args(["-in", s(&input), "-log", "none", "-echo", "none"]);
    for (name, value) in vars {
        cmd.args(["-var", name, value]);
    }
    let o = cmd.output().expect("lmp runs");
    assert!(
        o.status.success(),
        "lmp failed: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The atom rows of a LAMMPS dump text (its last `ITEM: ATOMS` block), by id: column name →
/// value.
fn dump_atoms(path: &Path) -> BTreeMap<u64, BTreeMap<String, f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let (head, rows) = text.rsplit_once("ITEM: ATOMS ").unwrap();
    assert!(!head.is_empty());
    let mut lines = rows.lines();
    let columns: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
    lines
        .map(|l| {
            let row: BTreeMap<String, f64> = columns
                .iter()
                .zip(l.split_whitespace())
                .map(|(c, v)| (c.to_string(), v.parse().unwrap()))
                .collect();
            (row["id"] as u64, row)
        })
        .collect()
}

/// Every `columns` entry of `got` within 1e-12 of `want`'s, for the same ids.
fn assert_same(
    want: &BTreeMap<u64, BTreeMap<String, f64>>,
    got: &BTreeMap<u64, BTreeMap<String, f64>>,
    columns: &[&str],
) {
    assert_eq!(
        want.keys().collect::<Vec<_>>(),
        got.keys().collect::<Vec<_>>()
    );
    for (id, w) in want {
        for c in columns {
            let (a, b) = (w[*c], got[id][*c]);
            assert!(
                (a - b).abs() <= 1e-12,
                "atom {id} {c}: grains {a}, LAMMPS {b}"
            );
        }
    }
}

/// A flowing state (the shipped steady incline at 17.5°: every grain moving and spinning).
fn flowing() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../golden/steady/quick/incline-17.5.ckpt")
}

/// A short incline run (n = 100, L = 10 d) into `out`, with `extra` flags.
fn small_run(out: &Path, extra: &[&str]) {
    let args = [
        "run",
        "--scene",
        "incline",
        "--set",
        "n=100",
        "--set",
        "length=10",
        "--steps",
        "300",
        "--out",
    ];
    ok(&grains(&[&args[..], &[s(out)], extra].concat()));
}

const LAMMPS_2D: &str = "units lj\ndimension 2\natom_style sphere\nboundary p f p\n";

/// LAMMPS's `read_dump` reads a grains LAMMPS dump (TIME before TIMESTEP, ids from 1) to the
/// same positions, velocities and types.
#[test]
fn lammps_read_dump_reads_a_grains_dump_to_the_same_values() {
    let Some(exe) = lmp_or_skip() else {
        return;
    };
    let d = tmp("lammps-roundtrip", "read-dump");
    // Two steps of the flowing state, dumped at each.
    ok(&grains(&[
        "resume",
        s(&flowing()),
        "--steps",
        "2",
        "--dump",
        "1e-9",
        "--force",
        "--dump-format",
        "lammps",
        "--out",
        s(&d.join("run")),
    ]));
    let dump = std::fs::read_dir(d.join("run/dump"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .max()
        .unwrap();
    let text = std::fs::read_to_string(&dump).unwrap();
    assert!(text.starts_with("ITEM: TIME\n"), "the order LAMMPS writes");
    let step = text.lines().nth(3).unwrap().to_string();
    let script = format!(
        "{LAMMPS_2D}region box block 0 10 -10 10 -0.5 0.5\ncreate_box 2 box\n\
         read_dump ${{DUMP}} ${{STEP}} x y vx vy type add keep box yes\n\
         write_dump all custom back.txt id type x y vx vy modify format float %.17g sort id\n"
    );
    run_lammps(&exe, &d, &script, &[("DUMP", s(&dump)), ("STEP", &step)]);
    let want = dump_atoms(&dump);
    assert!(
        want.contains_key(&1) && !want.contains_key(&0),
        "ids count from 1"
    );
    assert_same(
        &want,
        &dump_atoms(&d.join("back.txt")),
        &["type", "x", "y", "vx", "vy"],
    );
}

/// LAMMPS's `read_data` reads an exported data file to the same positions, velocities, spins
/// and radii, and gives each grain its grains mass (areal density × π r²) with no `set`.
#[test]
fn lammps_read_data_reads_an_exported_data_file_to_the_same_values() {
    let Some(exe) = lmp_or_skip() else {
        return;
    };
    let d = tmp("lammps-roundtrip", "read-data");
    let ckpt = flowing();
    let data = d.join("state.data");
    export(&ckpt, "lammps-data", &data);
    // The same state as grains' extended XYZ (x wrapped as in the data file).
    let xyz = d.join("state.xyz");
    export(&ckpt, "xyz", &xyz);
    let script = format!(
        "{LAMMPS_2D}read_data ${{DATA}}\nwrite_dump all custom back.txt id type x y vx vy \
         omegaz radius mass modify format float %.17g sort id\n"
    );
    run_lammps(&exe, &d, &script, &[("DATA", s(&data))]);
    let got = dump_atoms(&d.join("back.txt"));
    // Extended XYZ rows: species x y z vx vy vz id radius omega fixed speed.
    let want: BTreeMap<u64, BTreeMap<String, f64>> = std::fs::read_to_string(&xyz)
        .unwrap()
        .lines()
        .skip(2)
        .map(|l| {
            let f: Vec<f64> = l
                .split_whitespace()
                .skip(1)
                .map(|v| v.parse().unwrap())
                .collect();
            let density = 4.0 / std::f64::consts::PI;
            let row = [
                ("x", f[0]),
                ("y", f[1]),
                ("vx", f[3]),
                ("vy", f[4]),
                ("radius", f[7]),
                ("omegaz", f[8]),
                ("type", 1.0 + f[9]),
                ("mass", density * std::f64::consts::PI * f[7] * f[7]),
            ];
            (
                f[6] as u64,
                row.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
            )
        })
        .collect();
    assert!(
        want.values().filter(|r| r["omegaz"] != 0.0).count() > want.len() / 2,
        "a state of spinning grains"
    );
    assert_same(
        &want,
        &got,
        &["x", "y", "vx", "vy", "radius", "omegaz", "type", "mass"],
    );
}

/// The exported data file starts the same run, bit for bit, as the exported CSV; so does the
/// file with its density column rewritten in `set density/disc`'s convention (the areal
/// density). A density neither convention accepts is refused naming both, each with the
/// scene density that accepts the file, and a scene file with that density is accepted.
#[test]
fn an_exported_data_file_starts_the_same_run_as_the_csv_in_either_density_convention() {
    let d = tmp("lammps-roundtrip", "init");
    small_run(&d.join("run"), &[]);
    let ckpt = d.join("run/state.ckpt");
    let (csv, data) = (d.join("state.csv"), d.join("state.data"));
    export(&ckpt, "csv", &csv);
    export(&ckpt, "lammps-data", &data);
    let start = |init: &Path, out: &str, scene: &str| {
        let args = [
            "run",
            "--scene",
            scene,
            "--set",
            "length=10",
            "--steps",
            "20",
            "--init",
        ];
        let tail = ["--init-fixed-type", "2", "--out"];
        let fixed: &[&str] = if init.extension().is_some_and(|e| e == "data") {
            &tail[..]
        } else {
            &tail[2..]
        };
        grains(&[&args[..], &[s(init)], fixed, &[s(&d.join(out))]].concat())
    };
    let digest = |o: std::process::Output| ok(&o).lines().last().unwrap().to_string();
    let from_csv = digest(start(&csv, "a", "incline"));
    // A CSV counting from 0 (an export made before ids counted from 1) is refused, saying so.
    let zero = d.join("zero.csv");
    let csv_text = std::fs::read_to_string(&csv).unwrap();
    let first_row = csv_text.lines().nth(1).unwrap();
    let zero_row = format!("0,{}", first_row.split_once(',').unwrap().1);
    std::fs::write(&zero, csv_text.replacen(first_row, &zero_row, 1)).unwrap();
    let o = start(&zero, "z", "incline");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(
        err.contains("zero.csv:2: id = `0`") && err.contains("count from 1"),
        "{err}"
    );
    assert_eq!(digest(start(&data, "b", "incline")), from_csv);
    // The density column as `set density/disc` takes it: the areal density, 4/π.
    let text = std::fs::read_to_string(&data).unwrap();
    let rewrite = |density: &dyn Fn(f64) -> String| -> String {
        let mut in_atoms = false;
        text.lines()
            .map(|l| {
                if l.starts_with("Atoms") || l == "Velocities" {
                    in_atoms = l.starts_with("Atoms");
                }
                let f: Vec<&str> = l.split_whitespace().collect();
                if in_atoms && f.len() == 10 {
                    let r = 0.5 * f[2].parse::<f64>().unwrap();
                    let mut g: Vec<String> = f.iter().map(|x| x.to_string()).collect();
                    g[3] = density(r);
                    g.join(" ") + "\n"
                } else {
                    format!("{l}\n")
                }
            })
            .collect()
    };
    let disc = d.join("disc.data");
    std::fs::write(
        &disc,
        rewrite(&|_| format!("{:?}", 4.0 / std::f64::consts::PI)),
    )
    .unwrap();
    assert_eq!(digest(start(&disc, "c", "incline")), from_csv);
    // Areal density 2 in read_data's convention (density 3/(2r)): refused against the scene's
    // 4/π, the message naming both conventions with the setting each needs.
    let dense = d.join("dense.data");
    std::fs::write(&dense, rewrite(&|r| format!("{:?}", 1.5 / r))).unwrap();
    let o = start(&dense, "e", "incline");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("read_data's convention") && err.contains("set density/disc's convention"),
        "{err}"
    );
    let sphere_advice = err
        .split("(scene file: density = ")
        .nth(1)
        .and_then(|a| a.split(')').next())
        .unwrap()
        .parse::<f64>()
        .unwrap();
    assert!((sphere_advice - 2.0).abs() < 1e-12, "{err}");
    let scene = ok(&grains(&["scene", "show", "incline"]));
    let dense_scene = d.join("dense.toml");
    let density = scene.lines().find(|l| l.starts_with("density = ")).unwrap();
    std::fs::write(
        &dense_scene,
        scene.replace(density, &format!("density = {sphere_advice:?}")),
    )
    .unwrap();
    ok(&start(&dense, "f", s(&dense_scene)));
}
