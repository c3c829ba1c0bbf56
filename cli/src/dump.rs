//! `--dump DT --dump-format vtp|xyz|lammps`: a per-particle time series for ParaView and OVITO.
//! One file per dump in DIR/dump/, named by the step (`particles-STEP.vtp|xyz|lammpstrj`), so a
//! run resumed into the same DIR continues the series; for VTP, DIR/dump/particles.pvd (the
//! collection ParaView opens as one time series) is rewritten after every dump (the files found
//! at the first dump, then each new one), so it is complete after a kill too. Every file is written atomically.
//!
//! Columns, in every format: id, radius, position (x wrapped into the periodic cell, z = 0),
//! velocity (z = 0), ω, fixed (1 for a fixed grain), speed |v|. Floats are written with Rust's
//! shortest round-trip formatting: a reader gets the state's exact f64 values.

use crate::error::{io_failure, CliResult};
use crate::files;
use grains::World;
use std::fmt::Write;
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum DumpFormat {
    /// VTK XML PolyData, one .vtp per dump plus particles.pvd (ParaView).
    Vtp,
    /// Extended XYZ (OVITO, ASE).
    Xyz,
    /// LAMMPS dump text, atom style with radius (OVITO, LAMMPS tools).
    Lammps,
}

impl DumpFormat {
    /// The option's value naming this format (`--dump-format NAME`).
    pub fn name(self) -> &'static str {
        match self {
            DumpFormat::Vtp => "vtp",
            DumpFormat::Xyz => "xyz",
            DumpFormat::Lammps => "lammps",
        }
    }

    fn extension(self) -> &'static str {
        match self {
            DumpFormat::Vtp => "vtp",
            DumpFormat::Xyz => "xyz",
            DumpFormat::Lammps => "lammpstrj",
        }
    }
}

/// Writes the dumps of one run.
pub struct Dumper {
    pub stride: u64,
    pub format: DumpFormat,
    dir: PathBuf,
    /// The steps of the VTP files in `dir` (read from the directory at the first dump, so a
    /// resumed run's collection keeps the earlier frames; appended after).
    vtp_steps: std::sync::Mutex<Option<Vec<u64>>>,
}

impl Dumper {
    pub fn new(out: &Path, stride: u64, format: DumpFormat) -> Dumper {
        Dumper {
            stride,
            format,
            dir: out.join("dump"),
            vtp_steps: std::sync::Mutex::new(None),
        }
    }

    /// Dumps the world if its step falls on the stride.
    pub fn observe(&self, world: &World) -> CliResult<()> {
        if self.stride == 0 || !world.step_number().is_multiple_of(self.stride) {
            return Ok(());
        }
        let (parent, name) = (self.dir.parent().unwrap_or(Path::new(".")), "dump");
        files::create_subdir(parent, name)?;
        let text = match self.format {
            DumpFormat::Vtp => vtp(world),
            DumpFormat::Xyz => xyz(world),
            DumpFormat::Lammps => lammps(world),
        };
        files::write_atomic(
            &self.dir.join(file_name(world.step_number(), self.format)),
            text.as_bytes(),
        )?;
        if self.format == DumpFormat::Vtp {
            let mut known = self.vtp_steps.lock().expect("not poisoned");
            if known.is_none() {
                *known = Some(vtp_steps_in(&self.dir)?);
            }
            let steps = known.as_mut().expect("just read");
            if let Err(at) = steps.binary_search(&world.step_number()) {
                steps.insert(at, world.step_number());
            }
            files::write_atomic(
                &self.dir.join("particles.pvd"),
                pvd(steps, world.dt()).as_bytes(),
            )?;
        }
        Ok(())
    }
}

pub fn file_name(step: u64, format: DumpFormat) -> String {
    format!("particles-{step:010}.{}", format.extension())
}

/// One particle's row, in the columns every format writes.
struct Row {
    id: u32,
    radius: f64,
    x: f64,
    y: f64,
    vx: f64,
    vy: f64,
    omega: f64,
    fixed: u8,
    speed: f64,
}

fn rows(world: &World) -> impl Iterator<Item = Row> + '_ {
    let p = world.particles();
    (0..p.len()).map(move |k| {
        let b = &p.bodies[k];
        Row {
            id: p.ids[k],
            radius: b.radius,
            x: world.domain().wrap_x(b.pos.x),
            y: b.pos.y,
            vx: b.vel.x,
            vy: b.vel.y,
            omega: b.omega,
            fixed: u8::from(p.is_fixed(k)),
            speed: b.vel.length(),
        }
    })
}

/// One VTK XML PolyData file: every grain a vertex, its data as point arrays (velocity a
/// 3-component vector, so glyphs and stream tracers use it as is).
fn vtp(world: &World) -> String {
    let n = world.particles().len();
    let mut s = String::with_capacity(n * 200);
    let _ = write!(
        s,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" \
         byte_order=\"LittleEndian\">\n<PolyData>\n<FieldData>\n<DataArray type=\"Float64\" \
         Name=\"TIME\" NumberOfTuples=\"1\" format=\"ascii\">{:?}</DataArray>\n</FieldData>\n\
         <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\">\n<Points>\n<DataArray \
         type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n",
        world.time()
    );
    for r in rows(world) {
        let _ = writeln!(s, "{:?} {:?} 0", r.x, r.y);
    }
    s.push_str("</DataArray>\n</Points>\n<PointData Scalars=\"speed\" Vectors=\"velocity\">\n");
    let array = |s: &mut String, ty: &str, name: &str, comps: u32, f: &dyn Fn(&Row) -> String| {
        let _ = writeln!(
            s,
            "<DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{comps}\" \
             format=\"ascii\">"
        );
        for r in rows(world) {
            s.push_str(&f(&r));
            s.push('\n');
        }
        s.push_str("</DataArray>\n");
    };
    array(&mut s, "Int64", "id", 1, &|r| r.id.to_string());
    array(&mut s, "Float64", "radius", 1, &|r| {
        format!("{:?}", r.radius)
    });
    array(&mut s, "Float64", "velocity", 3, &|r| {
        format!("{:?} {:?} 0", r.vx, r.vy)
    });
    array(&mut s, "Float64", "omega", 1, &|r| format!("{:?}", r.omega));
    array(&mut s, "UInt8", "fixed", 1, &|r| r.fixed.to_string());
    array(&mut s, "Float64", "speed", 1, &|r| format!("{:?}", r.speed));
    s.push_str("</PointData>\n<Verts>\n");
    s.push_str("<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    for k in 0..n {
        let _ = writeln!(s, "{k}");
    }
    s.push_str("</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    for k in 1..=n {
        let _ = writeln!(s, "{k}");
    }
    s.push_str("</DataArray>\n</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n");
    s
}

/// The steps of the `particles-STEP.vtp` files in `dir`, sorted.
fn vtp_steps_in(dir: &Path) -> CliResult<Vec<u64>> {
    let mut steps: Vec<u64> = std::fs::read_dir(dir)
        .map_err(|e| io_failure(dir, e))?
        .filter_map(|entry| {
            let name = entry.ok()?.file_name().into_string().ok()?;
            name.strip_prefix("particles-")?
                .strip_suffix(".vtp")?
                .parse()
                .ok()
        })
        .collect();
    steps.sort_unstable();
    Ok(steps)
}

/// The ParaView collection of the VTP files at `steps` (sorted), each at its simulated time
/// (step × dt: the timestep is fixed for a run and its resumptions).
fn pvd(steps: &[u64], dt: f64) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n",
    );
    for &step in steps {
        let _ = writeln!(
            s,
            "<DataSet timestep=\"{:?}\" part=\"0\" file=\"{}\"/>",
            step as f64 * dt,
            file_name(step, DumpFormat::Vtp)
        );
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    s
}

/// Extended XYZ: the particle count, a comment line with the cell (periodic in x only) and
/// the column list, then one line per grain.
fn xyz(world: &World) -> String {
    let n = world.particles().len();
    let (_, y_hi) = world.particles().y_extent();
    let mut s = String::with_capacity(n * 160);
    let _ = writeln!(s, "{n}");
    let _ = writeln!(
        s,
        "Lattice=\"{:?} 0 0 0 {:?} 0 0 0 1\" Origin=\"0 0 -0.5\" pbc=\"T F F\" \
         Properties=species:S:1:pos:R:3:velo:R:3:id:I:1:radius:R:1:omega:R:1:fixed:I:1:speed:R:1 \
         Time={:?} Step={}",
        world.domain().length,
        y_hi.max(1.0),
        world.time(),
        world.step_number()
    );
    for r in rows(world) {
        let _ = writeln!(
            s,
            "{} {:?} {:?} 0 {:?} {:?} 0 {} {:?} {:?} {} {:?}",
            if r.fixed == 1 { "F" } else { "G" },
            r.x,
            r.y,
            r.vx,
            r.vy,
            r.id,
            r.radius,
            r.omega,
            r.fixed,
            r.speed
        );
    }
    s
}

/// LAMMPS dump text (`dump custom` layout): x periodic (pp), y and z fixed (ff, a unit slab).
fn lammps(world: &World) -> String {
    let n = world.particles().len();
    let (y_lo, y_hi) = world.particles().y_extent();
    let mut s = String::with_capacity(n * 160);
    let _ = write!(
        s,
        "ITEM: TIMESTEP\n{}\nITEM: TIME\n{:?}\nITEM: NUMBER OF ATOMS\n{n}\n\
         ITEM: BOX BOUNDS pp ff ff\n0 {:?}\n{:?} {:?}\n-0.5 0.5\n\
         ITEM: ATOMS id type radius x y z vx vy vz omegaz fixed speed\n",
        world.step_number(),
        world.time(),
        world.domain().length,
        y_lo,
        y_hi
    );
    for r in rows(world) {
        let _ = writeln!(
            s,
            "{} {} {:?} {:?} {:?} 0 {:?} {:?} 0 {:?} {} {:?}",
            r.id,
            1 + r.fixed,
            r.radius,
            r.x,
            r.y,
            r.vx,
            r.vy,
            r.omega,
            r.fixed,
            r.speed
        );
    }
    s
}
