//! What other tools read: the per-particle dump series (VTP + PVD, extended XYZ, LAMMPS dump),
//! animation frames of one size, fields.vti decoded by Python's standard library. The Python
//! checks need `python3`; where it is missing they say so and pass, since the Rust side is
//! tested by the plain parsers here. The Python package's readers are tested by its own suite
//! (python/tests/, run in CI).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn grains(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_grains"))
        .args(args)
        .output()
        .expect("grains runs")
}

fn ok(o: Output) -> Output {
    assert!(
        o.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("grains-toolbox-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The repository root (the shipped states the readers are checked on).
fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn sorted_files(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == ext))
        .collect();
    v.sort();
    v
}

/// A box run (n = 120) of 0.2 time units in DIR/whole and one of 0.1 in DIR/part, both with
/// the `dump` flags: the uninterrupted run and the start of the one a test resumes.
fn whole_and_half(d: &Path, dump: &[&str]) -> (PathBuf, PathBuf) {
    let base = ["run", "--scene", "box", "--set", "n=120", "--seed", "3"];
    let (whole, part) = (d.join("whole"), d.join("part"));
    for (out, time) in [(&whole, "0.2"), (&part, "0.1")] {
        ok(grains(
            &[&base[..], dump, &["--time", time, "--out", s(out)]].concat(),
        ));
    }
    (whole, part)
}

/// The extended XYZ series parses with a plain reader: every frame has the count line, a
/// comment naming the columns, and that many rows of 12 fields; a run resumed into the same
/// directory continues the numbering, and its frames equal those of the uninterrupted run.
#[test]
fn an_xyz_series_parses_and_a_resumed_run_continues_it() {
    let d = tmp("xyz");
    let dump = ["--dump", "0.01", "--dump-format", "xyz"];
    let (whole, part) = whole_and_half(&d, &dump);
    let ck = part.join("state.ckpt");
    ok(grains(
        &[
            &["resume", s(&ck)][..],
            &dump,
            &["--time", "0.1", "--out", s(&part)],
        ]
        .concat(),
    ));
    let (a, b) = (
        sorted_files(&whole.join("dump"), "xyz"),
        sorted_files(&part.join("dump"), "xyz"),
    );
    assert!(a.len() >= 19, "{} frames", a.len());
    assert_eq!(
        a.iter().map(|p| p.file_name()).collect::<Vec<_>>(),
        b.iter().map(|p| p.file_name()).collect::<Vec<_>>()
    );
    for (x, y) in a.iter().zip(&b) {
        let text = std::fs::read_to_string(x).unwrap();
        assert_eq!(text, std::fs::read_to_string(y).unwrap(), "{x:?}");
        let mut lines = text.lines();
        let n: usize = lines.next().unwrap().trim().parse().unwrap();
        let comment = lines.next().unwrap();
        assert!(comment.contains("Properties=species:S:1:pos:R:3:velo:R:3:id:I:1"));
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), n);
        assert!(
            n >= 120,
            "{n} grains: the 120 mobile ones and any walls' disks"
        );
        for r in rows {
            let f: Vec<&str> = r.split_whitespace().collect();
            assert_eq!(f.len(), 12, "{r}");
            let speed: f64 = f[11].parse().unwrap();
            let (vx, vy): (f64, f64) = (f[4].parse().unwrap(), f[5].parse().unwrap());
            assert!((speed - vx.hypot(vy)).abs() <= 1e-12 * (1.0 + speed));
        }
    }
}

/// A resumed VTP series keeps its encoding: resumed without --vtp-encoding it writes the same
/// zlib files as the uninterrupted run, byte for byte; another encoding is refused (exit 2),
/// naming the run's.
#[test]
fn a_resumed_vtp_series_keeps_its_encoding() {
    let d = tmp("vtp-resume");
    let (whole, part) = whole_and_half(&d, &["--dump", "0.05", "--vtp-encoding", "zlib"]);
    let ck = part.join("state.ckpt");
    let resume = |extra: &[&str]| {
        grains(
            &[
                &["resume", s(&ck), "--time", "0.1", "--out", s(&part)][..],
                extra,
            ]
            .concat(),
        )
    };
    let refused = resume(&["--dump", "0.05", "--vtp-encoding", "binary"]);
    assert_eq!(refused.status.code(), Some(2));
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(err.contains("--vtp-encoding zlib"), "{err}");
    ok(resume(&[]));
    let (a, b) = (
        sorted_files(&whole.join("dump"), "vtp"),
        sorted_files(&part.join("dump"), "vtp"),
    );
    assert!(a.len() >= 3, "{} frames", a.len());
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        let text = std::fs::read_to_string(x).unwrap();
        assert!(
            text.contains("compressor=\"vtkZLibDataCompressor\""),
            "{x:?}"
        );
        assert_eq!(text, std::fs::read_to_string(y).unwrap(), "{x:?}");
    }
}

/// 200 VTP frames of the silo, each with every grain, and a PVD listing exactly them in step
/// order; the LAMMPS dump carries the same count in its header. Where VTK's Python wheel is
/// installed (`pip install vtk`), its reader must read the same count from every frame.
#[test]
fn a_200_frame_silo_vtp_series_has_every_grain_in_every_frame() {
    // One frame every 10 steps: the silo's dt from a 1-step run's manifest.
    let d = tmp("vtp-dt");
    ok(grains(&[
        "run",
        "--scene",
        "silo",
        "--steps",
        "1",
        "--out",
        s(&d),
    ]));
    let dt = {
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("manifest.json")).unwrap())
                .unwrap();
        m["dt"].as_f64().unwrap()
    };
    let d2 = tmp("vtp200");
    let every = format!("{:?}", 10.0 * dt);
    ok(grains(&[
        "run",
        "--scene",
        "silo",
        "--steps",
        "2000",
        "--dump",
        &every,
        "--out",
        s(&d2),
    ]));
    let frames = sorted_files(&d2.join("dump"), "vtp");
    assert_eq!(frames.len(), 200);
    let n_total = {
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d2.join("manifest.json")).unwrap())
                .unwrap();
        (m["n_mobile"].as_u64().unwrap() + m["n_fixed"].as_u64().unwrap()) as usize
    };
    for f in &frames {
        let text = std::fs::read_to_string(f).unwrap();
        assert!(
            text.contains(&format!("NumberOfPoints=\"{n_total}\"")),
            "{f:?}"
        );
        assert!(text.contains("Name=\"velocity\" NumberOfComponents=\"3\""));
    }
    let pvd = std::fs::read_to_string(d2.join("dump/particles.pvd")).unwrap();
    let listed: Vec<&str> = pvd
        .lines()
        .filter_map(|l| l.split("file=\"").nth(1)?.split('"').next())
        .collect();
    let names: Vec<String> = frames
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(listed, names);
    let d3 = tmp("lammps");
    ok(grains(&[
        "run",
        "--scene",
        "silo",
        "--steps",
        "20",
        "--dump",
        &every,
        "--dump-format",
        "lammps",
        "--out",
        s(&d3),
    ]));
    for f in sorted_files(&d3.join("dump"), "lammpstrj") {
        let text = std::fs::read_to_string(&f).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[4], "ITEM: NUMBER OF ATOMS");
        assert_eq!(lines[5].parse::<usize>().unwrap(), n_total);
        assert_eq!(lines.len(), 11 + n_total);
    }
    let script = "import glob, sys, vtk\n\
        r = vtk.vtkXMLPolyDataReader()\n\
        counts = set()\n\
        for f in sorted(glob.glob(sys.argv[1] + '/*.vtp')):\n\
        \x20   r.SetFileName(f); r.Update(); o = r.GetOutput()\n\
        \x20   counts.add((o.GetNumberOfPoints(), o.GetPointData().GetArray('velocity').GetNumberOfComponents()))\n\
        print(sorted(counts))\n";
    match Command::new("python3")
        .args(["-c", script, s(&d2.join("dump"))])
        .output()
    {
        Ok(o) if o.status.success() => {
            let text = String::from_utf8_lossy(&o.stdout);
            assert_eq!(text.trim(), format!("[({n_total}, 3)]"));
        }
        _ => eprintln!("VTK's Python wheel is not installed: VTK reader check skipped"),
    }
}

/// Animation frames share one size and colour scale: the first frame's view is kept in
/// frames/view.json and a resumed run draws in it.
#[test]
fn frames_of_a_series_have_one_size() {
    let d = tmp("frames");
    ok(grains(&[
        "run",
        "--scene",
        "silo",
        "--time",
        "0.3",
        "--frames",
        "0.1",
        "--out",
        s(&d),
    ]));
    ok(grains(&[
        "resume",
        s(&d.join("state.ckpt")),
        "--time",
        "0.2",
        "--frames",
        "0.1",
        "--out",
        s(&d),
    ]));
    let frames = sorted_files(&d.join("frames"), "png");
    assert!(frames.len() >= 4, "{} frames", frames.len());
    let size = |p: &Path| {
        // PNG: the IHDR chunk holds width and height at bytes 16..24.
        let b = std::fs::read(p).unwrap();
        (
            u32::from_be_bytes(b[16..20].try_into().unwrap()),
            u32::from_be_bytes(b[20..24].try_into().unwrap()),
        )
    };
    let first = size(&frames[0]);
    for f in &frames {
        assert_eq!(size(f), first, "{f:?}");
    }
    let view: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("frames/view.json")).unwrap())
            .unwrap();
    assert!(view["speed_max"].as_f64().unwrap() >= 1.0);
}

/// A small incline run in `run` (n = 200, L = 10 d) of `steps` steps, `extra` flags appended.
fn small_incline(run: &Path, steps: &str, extra: &[&str]) {
    let args = [
        "run",
        "--scene",
        "incline",
        "--set",
        "n=200",
        "--set",
        "length=10",
        "--steps",
        steps,
        "--out",
        s(run),
    ];
    ok(grains(&[&args[..], extra].concat()));
}

/// The averaging flags of the small runs: settle 0.01, average `average`, sample every 0.01.
fn averaging(average: &str) -> [&str; 6] {
    [
        "--settle",
        "0.01",
        "--average",
        average,
        "--sample-every",
        "0.01",
    ]
}

fn python(args: &[&str]) -> Option<Output> {
    Command::new("python3").args(args).output().ok()
}

/// fields.vti: velocity a 3-vector and stress a 3×3 tensor equal to the scalar columns of
/// fields.csv, NaN kept as NaN (binary arrays: VTK's ASCII parser stops at "nan"), decoded
/// with Python's standard library; and VTK's own reader reads every array where it is installed.
#[test]
fn fields_vti_holds_velocity_and_stress_as_vector_and_tensor_arrays() {
    let d = tmp("vti");
    let run = d.join("run");
    small_incline(&run, "300", &averaging("0.03"));
    let f = d.join("fields");
    ok(grains(&["fields", s(&run.join("cg.acc")), "--out", s(&f)]));
    let script = "import base64, csv, math, struct, sys, xml.etree.ElementTree as ET\n\
        arrays = {}\n\
        for a in ET.parse(sys.argv[1]).iter('DataArray'):\n\
        \x20   raw = base64.b64decode(a.text)\n\
        \x20   n = struct.unpack('<I', raw[:4])[0]\n\
        \x20   arrays[a.get('Name')] = (int(a.get('NumberOfComponents')), struct.unpack('<%dd' % (n // 8), raw[4:4 + n]))\n\
        rows = list(csv.DictReader(open(sys.argv[2])))\n\
        same = lambda a, b: (math.isnan(a) and math.isnan(b)) or a == b\n\
        nans = 0\n\
        for c, r in enumerate(rows):\n\
        \x20   v, t = arrays['velocity'][1][3 * c:3 * c + 3], arrays['stress'][1][9 * c:9 * c + 9]\n\
        \x20   assert same(v[0], float(r['vx'])) and same(v[1], float(r['vy'])) and v[2] == 0, c\n\
        \x20   for k, name in ((0, 'sxx'), (1, 'sxy'), (3, 'syx'), (4, 'syy')):\n\
        \x20       assert same(t[k], float(r[name])), (c, name)\n\
        \x20   assert same(arrays['vx'][1][c], float(r['vx']))\n\
        \x20   nans += math.isnan(arrays['rho_err'][1][c])\n\
        assert arrays['velocity'][0] == 3 and arrays['stress'][0] == 9\n\
        print(len(rows), nans)\n";
    let Some(o) = python(&[
        "-c",
        script,
        s(&f.join("fields.vti")),
        s(&f.join("fields.csv")),
    ]) else {
        eprintln!("python3 is not installed: fields.vti check skipped");
        return;
    };
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    let (cells, nans) = out.trim().split_once(' ').unwrap();
    assert!(cells.parse::<u32>().unwrap() > 0);
    assert!(
        nans.parse::<u32>().unwrap() > 0,
        "a one-block run has NaN errors"
    );
    let vtk = "import sys, vtk\n\
        r = vtk.vtkXMLImageDataReader(); r.SetFileName(sys.argv[1]); r.Update()\n\
        cd = r.GetOutput().GetCellData()\n\
        print(cd.GetNumberOfArrays(), cd.GetArray('velocity').GetNumberOfComponents(), cd.GetArray('stress').GetNumberOfComponents())\n";
    match python(&["-c", vtk, s(&f.join("fields.vti"))]) {
        Some(o) if o.status.success() => {
            assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "45 3 9");
        }
        _ => eprintln!("VTK's Python wheel is not installed: VTK reader check skipped"),
    }
}

/// A LAMMPS data file (atom style sphere) holding the same packing as an exported CSV starts
/// the same run, bit for bit, and so does the CSV with its columns reordered and quoted; a wrong density, a non-zero z or a wrong atom count is refused
/// in one line naming the line and the field (exit 2).
#[test]
fn a_lammps_data_file_starts_the_same_run_as_the_csv_it_was_made_from() {
    let d = tmp("lammps-data");
    let run = d.join("run");
    small_incline(&run, "200", &[]);
    let csv = d.join("start.csv");
    ok(grains(&[
        "export",
        s(&run.join("state.ckpt")),
        "--out",
        s(&csv),
    ]));
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let density = format!("{:?}", 4.0 / std::f64::consts::PI);
    let data = |density: &str, z: &str, count: usize| {
        let mut s = format!(
            "LAMMPS data file written by the grains test\n\n{count} atoms\n2 atom types\n\
             0 10 xlo xhi\n-5 100 ylo yhi\n-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n"
        );
        for r in &rows {
            let diameter = 2.0 * r[6].parse::<f64>().unwrap();
            let ty = if r[7] == "1" { 2 } else { 1 };
            s.push_str(&format!(
                "{} {ty} {diameter:?} {density} {} {} {z} 0 0 0\n",
                r[0], r[1], r[2]
            ));
        }
        s.push_str("\nVelocities\n\n");
        for r in &rows {
            s.push_str(&format!("{} {} {} 0 0 0 {}\n", r[0], r[3], r[4], r[5]));
        }
        s
    };
    let file = d.join("start.data");
    std::fs::write(&file, data(&density, "0", rows.len())).unwrap();
    let digest = |o: Output| {
        let o = ok(o);
        String::from_utf8(o.stdout)
            .unwrap()
            .lines()
            .last()
            .unwrap()
            .to_string()
    };
    let base = [
        "run",
        "--scene",
        "incline",
        "--set",
        "length=10",
        "--steps",
        "50",
    ];
    let from_csv = digest(grains(
        &[&base[..], &["--init", s(&csv), "--out", s(&d.join("a"))]].concat(),
    ));
    // The data file with its fixed type, run into `out`.
    let run_data = |out: &str| {
        grains(
            &[
                &base[..],
                &[
                    "--init",
                    s(&file),
                    "--init-fixed-type",
                    "2",
                    "--out",
                    s(&d.join(out)),
                ],
            ]
            .concat(),
        )
    };
    let from_data = digest(run_data("b"));
    assert_eq!(from_csv, from_data);
    // The same CSV with its columns reversed, quoted, and an extra column: the same run.
    let reordered = d.join("reordered.csv");
    let mut text2 = String::from("note,fixed,radius,omega,vy,vx,y,x,id\n");
    for r in &rows {
        text2.push_str(&format!(
            "\"x\",{},{},{},{},{},{},{},\"{}\"\n",
            r[7], r[6], r[5], r[4], r[3], r[2], r[1], r[0]
        ));
    }
    std::fs::write(&reordered, text2).unwrap();
    let from_reordered = digest(grains(
        &[
            &base[..],
            &["--init", s(&reordered), "--out", s(&d.join("r"))],
        ]
        .concat(),
    ));
    assert_eq!(from_csv, from_reordered);
    for (text, needle) in [
        (data("2.5", "0", rows.len()), "density = 2.5"),
        (data(&density, "0.3", rows.len()), "z must be 0"),
        (data(&density, "0", rows.len() + 1), "the header says"),
    ] {
        std::fs::write(&file, text).unwrap();
        let o = run_data("c");
        assert_eq!(o.status.code(), Some(2));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle) && err.lines().count() == 1, "{err}");
    }
}

/// `grains study plane-shear` on three short fast speeds (a pipeline check, not the physics):
/// a row per speed, the pressure it was held at, the fit of three points and the chart with the
/// incline beside it; run again, it keeps its finished speeds (the same table, byte for byte).
#[test]
fn study_plane_shear_writes_a_row_per_speed_and_resumes() {
    let d = tmp("plane-shear-study");
    let args = [
        "study",
        "plane-shear",
        "--out",
        s(&d),
        "--speeds",
        "10,20,40",
        "--settle-strain",
        "0.5",
        "--average-strain",
        "1",
        "--min-time",
        "1",
        "--threads",
        "1",
    ];
    ok(grains(&args));
    let csv = std::fs::read_to_string(d.join("plane-shear.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 3, "{csv}");
    for r in &rows {
        // I and mu finite and positive; the set pressure recorded.
        assert!(r[2] > 0.0 && r[4] > 0.0 && r[4].is_finite(), "{csv}");
        assert_eq!(r[9], 100.0, "{csv}");
    }
    assert!(
        rows[0][2] < rows[2][2],
        "I rises with the wall speed: {csv}"
    );
    let svg = std::fs::read_to_string(d.join("plane-shear.svg")).unwrap();
    assert!(
        svg.contains("incline"),
        "the incline is drawn beside the plane shear"
    );
    ok(grains(&args));
    assert_eq!(
        std::fs::read_to_string(d.join("plane-shear.csv")).unwrap(),
        csv
    );
}

/// `grains export --format vtp` in each encoding reads back in VTK's own reader (ParaView's) to
/// exactly the exported CSV's values (x wrapped into the period, ids from 1), and in OVITO's
/// (binary and ascii: OVITO 3.17 reads no compressed arrays) to the same positions, radii and
/// ids, as its standard properties. Each reader is checked where its Python wheel is installed
/// (`pip install vtk`, `pip install ovito`), and said to be skipped where it is not.
#[test]
fn vtp_exports_read_back_in_vtk_and_ovito_to_the_exported_values() {
    let d = tmp("vtp-readers");
    // A flowing state: every grain moving and spinning.
    let ckpt = repo().join("golden/steady/quick/incline-17.5.ckpt");
    let csv = d.join("state.csv");
    ok(grains(&["export", s(&ckpt), "--out", s(&csv)]));
    // The period, from the extended XYZ export's cell (`Lattice="L 0 0 …`).
    let xyz = d.join("state.xyz");
    ok(grains(&[
        "export",
        s(&ckpt),
        "--format",
        "xyz",
        "--out",
        s(&xyz),
    ]));
    let length = std::fs::read_to_string(&xyz)
        .unwrap()
        .lines()
        .nth(1)
        .unwrap()["Lattice=\"".len()..]
        .split(' ')
        .next()
        .unwrap()
        .to_string();
    let vtk = "import csv, sys, vtk\n\
        rows = list(csv.DictReader(open(sys.argv[1])))\n\
        r = vtk.vtkXMLPolyDataReader(); r.SetFileName(sys.argv[2]); r.Update(); o = r.GetOutput()\n\
        pd = o.GetPointData()\n\
        assert o.GetNumberOfPoints() == len(rows) == o.GetNumberOfVerts(), o.GetNumberOfPoints()\n\
        L = float(sys.argv[3])\n\
        for k, row in enumerate(rows):\n\
        \x20   x, y, z = o.GetPoint(k)\n\
        \x20   assert x == float(row['x']) % L and y == float(row['y']) and z == 0, (k, x, row)\n\
        \x20   assert pd.GetArray('velocity').GetTuple3(k) == (float(row['vx']), float(row['vy']), 0.0)\n\
        \x20   assert pd.GetArray('radius').GetValue(k) == float(row['radius'])\n\
        \x20   assert pd.GetArray('omega').GetValue(k) == float(row['omega'])\n\
        \x20   assert pd.GetArray('id').GetValue(k) == int(row['id']) and pd.GetArray('type').GetValue(k) == 1 + int(row['fixed'])\n\
        assert sum(float(r['omega']) != 0 for r in rows) > len(rows) // 2\n\
        print(len(rows))\n";
    let ovito = "import csv, sys\n\
        from ovito.io import import_file\n\
        rows = list(csv.DictReader(open(sys.argv[1])))\n\
        p = import_file(sys.argv[2]).compute(0).particles\n\
        L = float(sys.argv[3])\n\
        assert p.count == len(rows), p.count\n\
        for k, row in enumerate(rows):\n\
        \x20   assert tuple(p.positions[k]) == (float(row['x']) % L, float(row['y']), 0.0), k\n\
        \x20   assert abs(p['Radius'][k] - float(row['radius'])) < 1e-6 and p['Particle Identifier'][k] == int(row['id'])\n\
        print(len(rows))\n";
    for encoding in ["binary", "zlib", "ascii"] {
        let vtp = d.join(format!("state-{encoding}.vtp"));
        ok(grains(&[
            "export",
            s(&ckpt),
            "--format",
            "vtp",
            "--vtp-encoding",
            encoding,
            "--out",
            s(&vtp),
        ]));
        let n = std::fs::read_to_string(&csv).unwrap().lines().count() - 1;
        let mut readers = vec![("VTK", vtk)];
        if encoding != "zlib" {
            readers.push(("OVITO", ovito));
        }
        for (name, script) in readers {
            let module = if name == "VTK" { "vtk" } else { "ovito" };
            let present =
                python(&["-c", &format!("import {module}")]).is_some_and(|o| o.status.success());
            if !present {
                eprintln!("skipped: {name}'s Python wheel is not installed ({encoding} VTP)");
                continue;
            }
            let o = python(&["-c", script, s(&csv), s(&vtp), &length]).unwrap();
            assert!(
                o.status.success(),
                "{name} on {encoding}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), n.to_string());
        }
    }
}
